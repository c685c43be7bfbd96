# Verify the cylindrical curvature terms of div(kappa grad A) for A = A(r) in the local basis,
# by computing the operator on the Cartesian components and rotating back.
import sympy as sp
x, y = sp.symbols('x y', real=True)
r, th = sp.symbols('r theta', positive=True)
R = sp.sqrt(x**2 + y**2)
k = sp.Function('k')
names = ['rr','tt','zz','rt','rz','tz']
f = {n: sp.Function(n) for n in names}
Aloc = lambda s: sp.Matrix([[f['rr'](s), f['rt'](s), f['rz'](s)],
                            [f['rt'](s), f['tt'](s), f['tz'](s)],
                            [f['rz'](s), f['tz'](s), f['zz'](s)]])
c, s_ = x/R, y/R
Q = sp.Matrix([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])  # columns e_r, e_theta, e_z
Acart = Q*Aloc(R)*Q.T
kap = k(R)
op = sp.zeros(3, 3)
for i in range(3):
    for j in range(3):
        op[i, j] = sp.diff(kap*sp.diff(Acart[i, j], x), x) + sp.diff(kap*sp.diff(Acart[i, j], y), y)
sub = {x: r*sp.cos(th), y: r*sp.sin(th)}
Qp = Q.subs(sub)
loc = sp.simplify((Qp.T*op.subs(sub)*Qp).applyfunc(lambda e: sp.simplify(e)))
def radial(g): return sp.diff(r*k(r)*sp.diff(g(r), r), r)/r
A = {n: f[n](r) for n in names}
claim = {
 'rr': radial(f['rr']) - 2*k(r)*(A['rr']-A['tt'])/r**2,
 'tt': radial(f['tt']) + 2*k(r)*(A['rr']-A['tt'])/r**2,
 'zz': radial(f['zz']),
 'rt': radial(f['rt']) - 4*k(r)*A['rt']/r**2,
 'rz': radial(f['rz']) - k(r)*A['rz']/r**2,
 'tz': radial(f['tz']) - k(r)*A['tz']/r**2,
}
idx = {'rr':(0,0),'tt':(1,1),'zz':(2,2),'rt':(0,1),'rz':(0,2),'tz':(1,2)}
for n,(i,j) in idx.items():
    d = sp.simplify(sp.expand(loc[i,j] - claim[n]))
    print(n, 'difference:', d)
print('trace of curvature part:', sp.simplify(loc[0,0]+loc[1,1]+loc[2,2] - sum(radial(f[n]) for n in ['rr','tt','zz'])))
