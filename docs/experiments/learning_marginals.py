#!/usr/bin/env python3
"""The marginal values behind docs/learning.md, from the paper's learning curves alone.

Psi_e(n) = a_e n^(-b_e); one more bit for model e is worth |dPsi_e/dbit| = a_e b_e n^(-b_e-1) / D_e.
cldnav's C2 is normalised by S2 = H mean_e[(a_e b_e / E) A_e^(-b_e-1) B T0 / D_e] (fixed at the
mission's start), C1 = -(1/H) sum Gamma. So per unit of spectral efficiency at one step, the
pull of C2 on sensor k (model e) relative to C1's is
    rho_e(n) = (alpha2 / alpha1) * a_e b_e n^(-b_e-1) / D_e / mean_e'[a_e' b_e' A_e'^(-b_e'-1) / D_e'].
Run: python3 docs/experiments/learning_marginals.py
"""

MODELS = {"cnn": (1.718, 0.3781), "svm": (4.55, 0.7268)}  # (a, b), the paper's
D = 2.0e4  # bits per sample, both models (factory, warehouse)
ALPHA1, ALPHA2 = 0.2, 1.0  # the built-in scenes' rate and learning weights


def per_bit(a, b, n):
    return a * b * n ** (-b - 1.0) / D


def main():
    for a0 in (10, 100, 1000):
        mean0 = sum(per_bit(a, b, a0) for a, b in MODELS.values()) / len(MODELS)
        print(f"A_e = {a0}: per-bit value at the start (1e-9 error per bit):",
              ", ".join(f"{k} {per_bit(a, b, a0) * 1e9:.4g}" for k, (a, b) in MODELS.items()))
        for n in sorted({a0, 2 * a0, 500, 1000, 1900, 4000} - set(range(a0))):
            rho = {k: ALPHA2 / ALPHA1 * per_bit(a, b, n) / mean0 for k, (a, b) in MODELS.items()}
            print(f"  n = {n:5d}: C2 pull / C1 pull  cnn {rho['cnn']:.3g}  svm {rho['svm']:.3g}"
                  f"  (cnn/svm {rho['cnn'] / rho['svm']:.3g})")
    (ac, bc), (as_, bs) = MODELS["cnn"], MODELS["svm"]
    # a_c b_c n^(-b_c-1) = a_s b_s n^(-b_s-1)  <=>  n^(b_s - b_c) = a_s b_s / (a_c b_c)
    flip = (as_ * bs / (ac * bc)) ** (1.0 / (bs - bc))
    print(f"equal per-sample value at n = {flip:.1f} samples (each model); "
          "below it the svm gains more per bit, above it the cnn")


if __name__ == "__main__":
    main()
