# Verify: for v = v(r) e_theta, in the local basis the law sees a simple shear of rate r d(v/r)/dr.
import sympy as sp
x, y = sp.symbols('x y', real=True)
r, th = sp.symbols('r theta', positive=True)
R = sp.sqrt(x**2 + y**2)
v = sp.Function('v')
c, s = x/R, y/R
vel = sp.Matrix([-s*v(R), c*v(R), 0])
L = sp.Matrix(3, 3, lambda i, j: sp.diff(vel[i], [x, y, sp.Symbol('zz')][j]) if j < 2 else 0)
D = (L + L.T)/2; W = (L - L.T)/2
Q = sp.Matrix([[sp.cos(th), -sp.sin(th), 0], [sp.sin(th), sp.cos(th), 0], [0, 0, 1]])
J = sp.simplify(Q.T*sp.diff(Q, th))  # the basis turns with d/dt = (v/r) d/dtheta
sub = {x: r*sp.cos(th), y: r*sp.sin(th)}
Dl = sp.simplify(Q.T*D.subs(sub)*Q)
Wl = sp.simplify(Q.T*W.subs(sub)*Q - v(r)/r*J)
g = r*sp.diff(v(r)/r, r)
E_tr = sp.Matrix([[0, 0, 0], [1, 0, 0], [0, 0, 0]])  # e_theta (x) e_r
print('D - g/2 (e_t e_r + e_r e_t):', sp.simplify(Dl - g/2*(E_tr + E_tr.T)))
print('W_eff - g/2 (e_t e_r - e_r e_t):', sp.simplify(Wl - g/2*(E_tr - E_tr.T)))
