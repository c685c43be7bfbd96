//! Friction laws `μ(I)` of the inertia rheology, behind one trait.

/// A friction law `μ(I)`: increasing in the inertia number `I ≥ 0`, from the
/// static friction `μ(0) = μ_s` toward a limit (possibly infinite).
pub trait FrictionLaw {
    /// `μ(I)` (dimensionless).
    fn friction(&self, inertia_number: f64) -> f64;
    /// `dμ/dI`.
    fn friction_slope(&self, inertia_number: f64) -> f64;
    /// Static friction `μ_s = μ(0)`.
    fn static_friction(&self) -> f64;
    /// Supremum of `μ(I)` over `I ≥ 0` (`∞` for an unbounded law).
    fn limiting_friction(&self) -> f64;
    /// The inverse `I(μ)` and `dI/dμ`, for `μ_s < μ < limiting_friction`.
    /// `None` outside that window.
    fn inertia_number(&self, friction: f64) -> Option<(f64, f64)>;
}

/// The paper's law, Sec. 3: `μ(I) = μ_s + μ_1 I^β`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLaw {
    /// Static friction `μ_s`.
    pub mu_s: f64,
    /// Coefficient `μ_1` (> 0 for a unique steady rate).
    pub mu_1: f64,
    /// Exponent `β` (> 0).
    pub beta: f64,
}

impl FrictionLaw for PowerLaw {
    #[inline]
    fn friction(&self, i: f64) -> f64 {
        // β = 1 (the paper's law) is common enough to spare the powf.
        if self.beta == 1.0 {
            self.mu_s + self.mu_1 * i
        } else {
            self.mu_s + self.mu_1 * i.powf(self.beta)
        }
    }
    #[inline]
    fn friction_slope(&self, i: f64) -> f64 {
        if self.beta == 1.0 {
            self.mu_1
        } else {
            self.mu_1 * self.beta * i.powf(self.beta - 1.0)
        }
    }
    #[inline]
    fn static_friction(&self) -> f64 {
        self.mu_s
    }
    #[inline]
    fn limiting_friction(&self) -> f64 {
        f64::INFINITY
    }
    fn inertia_number(&self, mu: f64) -> Option<(f64, f64)> {
        if !(mu > self.mu_s && mu.is_finite()) {
            return None;
        }
        let x = (mu - self.mu_s) / self.mu_1;
        let i = if self.beta == 1.0 {
            x
        } else {
            x.powf(1.0 / self.beta)
        };
        Some((i, i / (self.beta * (mu - self.mu_s))))
    }
}

/// The saturating law of Jop, Forterre & Pouliquen (2006):
/// `μ(I) = μ_s + (μ_2 − μ_s)/(1 + I_0/I)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JopLaw {
    /// Static friction `μ_s`.
    pub mu_s: f64,
    /// Limiting friction `μ_2 > μ_s` as `I → ∞`.
    pub mu_2: f64,
    /// Inertia number scale `I_0 > 0`.
    pub i_0: f64,
}

impl FrictionLaw for JopLaw {
    #[inline]
    fn friction(&self, i: f64) -> f64 {
        self.mu_s + (self.mu_2 - self.mu_s) * i / (i + self.i_0)
    }
    #[inline]
    fn friction_slope(&self, i: f64) -> f64 {
        (self.mu_2 - self.mu_s) * self.i_0 / (i + self.i_0).powi(2)
    }
    #[inline]
    fn static_friction(&self) -> f64 {
        self.mu_s
    }
    #[inline]
    fn limiting_friction(&self) -> f64 {
        self.mu_2
    }
    fn inertia_number(&self, mu: f64) -> Option<(f64, f64)> {
        if !(mu > self.mu_s && mu < self.mu_2) {
            return None;
        }
        let i = self.i_0 * (mu - self.mu_s) / (self.mu_2 - mu);
        let di = self.i_0 * (self.mu_2 - self.mu_s) / (self.mu_2 - mu).powi(2);
        Some((i, di))
    }
}

/// One of the supported friction laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Friction {
    /// `μ_s + μ_1 I^β`.
    Power(PowerLaw),
    /// `μ_s + (μ_2 − μ_s)/(1 + I_0/I)`.
    Jop(JopLaw),
}

/// Static dispatch to the law (a match the compiler inlines, where a
/// `&dyn FrictionLaw` would cost an indirect call per face and evaluation).
macro_rules! dispatch {
    ($self:ident, $law:ident => $e:expr) => {
        match $self {
            Friction::Power($law) => $e,
            Friction::Jop($law) => $e,
        }
    };
}

impl FrictionLaw for Friction {
    #[inline]
    fn friction(&self, i: f64) -> f64 {
        dispatch!(self, l => l.friction(i))
    }
    #[inline]
    fn friction_slope(&self, i: f64) -> f64 {
        dispatch!(self, l => l.friction_slope(i))
    }
    #[inline]
    fn static_friction(&self) -> f64 {
        dispatch!(self, l => l.static_friction())
    }
    #[inline]
    fn limiting_friction(&self) -> f64 {
        dispatch!(self, l => l.limiting_friction())
    }
    #[inline]
    fn inertia_number(&self, mu: f64) -> Option<(f64, f64)> {
        dispatch!(self, l => l.inertia_number(mu))
    }
}
