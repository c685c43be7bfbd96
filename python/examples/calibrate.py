"""Calibrate the diffusion (alpha_bar) and the wall parameter (nu_bar_s)
of the dense paper case against measured profiles, with scipy.optimize and
rodflow's exact sensitivities as the Jacobian (docs/python.md).

The "measurements" here are synthetic: theta and v at 12 heights from the
model at alpha_bar = 0.005, nu_bar_s = 0.05, with Gaussian noise of the
given sigmas (seeded). Run:
    .venv/bin/python python/examples/calibrate.py [--noise 1]
"""

import argparse
import pathlib

import numpy as np
from scipy.optimize import least_squares

import rodflow

REPO = pathlib.Path(__file__).resolve().parents[2]
BASE = rodflow.Scenario.from_file(REPO / "scenarios" / "paper-dense" / "alpha-0.005_nu-0.05.json")
PARAMETERS = ["orientation.alpha_bar", "orientation.nu_bar_s"]
HEIGHTS_M = np.linspace(0.01, 0.18, 12)
SIGMA_THETA_DEG, SIGMA_V_M_S = 0.05, 1e-4


def measure(noise, seed=1):
    """Synthetic data: (theta in degree, v in m/s) at HEIGHTS_M."""
    ds = rodflow.steady(BASE, error_estimate=False)
    rng = np.random.default_rng(seed)
    theta = np.interp(HEIGHTS_M, ds.y, ds.theta) + noise * SIGMA_THETA_DEG * rng.standard_normal(HEIGHTS_M.size)
    v = np.interp(HEIGHTS_M, ds.y, ds.v) + noise * SIGMA_V_M_S * rng.standard_normal(HEIGHTS_M.size)
    return theta, v


def model(p):
    """The steady solve at parameters p, with its sensitivities."""
    s = BASE.with_values(dict(zip(PARAMETERS, p)))
    return rodflow.steady(s, sensitivities=PARAMETERS, error_estimate=False)


def calibrate(theta, v, start=(0.01, 0.02)):
    """Weighted least squares; returns the fit and the parameters' sigmas."""
    cache = {}

    def solved(p):
        key = tuple(p)
        if key not in cache:
            cache[key] = model(p)
        return cache[key]

    def residual(p):
        ds = solved(p)
        r_theta = (np.interp(HEIGHTS_M, ds.y, ds.theta) - theta) / SIGMA_THETA_DEG
        r_v = (np.interp(HEIGHTS_M, ds.y, ds.v) - v) / SIGMA_V_M_S
        return np.concatenate([r_theta, r_v])

    def jacobian(p):
        ds = solved(p)
        columns = []
        for name in PARAMETERS:
            d_theta = np.interp(HEIGHTS_M, ds.y, ds[f"sensitivities/{name}/theta"]) / SIGMA_THETA_DEG
            d_v = np.interp(HEIGHTS_M, ds.y, ds[f"sensitivities/{name}/v"]) / SIGMA_V_M_S
            columns.append(np.concatenate([d_theta, d_v]))
        return np.stack(columns, axis=1)

    fit = least_squares(residual, start, jac=jacobian, bounds=([1e-4, 1e-3], [0.05, 0.5]), x_scale="jac")
    covariance = np.linalg.inv(fit.jac.T @ fit.jac)
    return fit, np.sqrt(np.diag(covariance))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--noise", type=float, default=1.0, help="noise in units of the sigmas")
    args = parser.parse_args()
    fit, sigma = calibrate(*measure(args.noise))
    for name, value, s in zip(PARAMETERS, fit.x, sigma):
        print(f"{name} = {value:.5f} ± {s:.5f}")
    print(f"chi2 = {2 * fit.cost:.2f} for {fit.fun.size - fit.x.size} degrees of freedom, {fit.nfev} solves")


if __name__ == "__main__":
    main()
