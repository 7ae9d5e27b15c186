"""The polynomial coefficients of ``crates/nonholo/src/elementary.rs``: near-minimax fits
(Chebyshev interpolation, mpmath's ``chebyfit``, at 50 digits) of

- S(z) = (sin √z / √z − 1) / z and C(z) = (cos √z − 1) / z on z ∈ [0, (π/4)²], so that
  sin r = r + r·r²·S(r²) and cos r = 1 + r²·C(r²) for |r| ≤ π/4;
- A(w) = atanh √w / √w on w ∈ [0, f_max²], f_max = (√2 − 1)/(√2 + 1), so that
  ln m = 2f·A(f²) with f = (m − 1)/(m + 1) for m in [√2/2, √2];

each rounded to the nearest double, printed as Rust constants with their fit's error.

    pip install "mpmath>=1.4" && python tools/minimax.py
"""

from __future__ import annotations

import mpmath as mp

mp.mp.dps = 50

#: (name, function, interval's end, terms, what the polynomial is of).
FITS = [
    ("SIN", lambda z: (mp.sin(mp.sqrt(z)) / mp.sqrt(z) - 1) / z if z else mp.mpf(-1) / 6,
     (mp.pi / 4) ** 2, 6, "(sin r / r − 1)/r² in r², |r| ≤ π/4"),
    ("COS", lambda z: (mp.cos(mp.sqrt(z)) - 1) / z if z else mp.mpf(-1) / 2,
     (mp.pi / 4) ** 2, 7, "(cos r − 1)/r² in r², |r| ≤ π/4"),
    ("ATANH", lambda w: mp.atanh(mp.sqrt(w)) / mp.sqrt(w) if w else mp.mpf(1),
     ((mp.sqrt(2) - 1) / (mp.sqrt(2) + 1)) ** 2, 8, "atanh f / f in f², |f| ≤ (√2 − 1)/(√2 + 1)"),
]


def coefficients() -> dict[str, list[float]]:
    """Each fit's coefficients, constant term first, rounded to doubles."""
    out = {}
    for name, f, end, terms, _ in FITS:
        out[name] = [float(c) for c in mp.chebyfit(f, [0, end], terms, asc=True)]
    return out


def main() -> None:
    for (name, f, end, terms, what), values in zip(FITS, coefficients().values(), strict=True):
        _, error = mp.chebyfit(f, [0, end], terms, error=True, asc=True)
        print(f"/// {what}: fit error {mp.nstr(error, 2)}.")
        print(f"const {name}: [f64; {terms}] = [")
        for c in values:
            print(f"    {c!r},")
        print("];")


if __name__ == "__main__":
    main()
