"""A notch filter for the feedback: the wrist's tendon mode kept out of what the law feeds back (ROS-free).

The wrist rings on its elastic tendons at about 6 Hz (ζ ≈ 0.2, ``bench/bench_mode.py``). Everything the
computed-torque feedback passes near that frequency, the tracker's noise and the ringing the camera sees
50 ms late, goes back to the spools and rings the mode again. The feedback error goes through

    H(s) = (s² + ω₀²) / (s² + 2 ζ ω₀ s + ω₀²),    ω₀ = 2π f₀,

unity at DC (the integral and the holds are untouched), zero at f₀, and ζ sets the width: the band where the
gain is below 1/√2 is 2 ζ f₀ wide. Discretised by the bilinear transform prewarped at ω₀ (the zero stays at f₀
exactly) for the loop's sample time T:

    k = ω₀ / tan(ω₀ T / 2)
    y[n] = (b₀ x[n] + b₁ x[n−1] + b₂ x[n−2] − a₁ y[n−1] − a₂ y[n−2]),
    b₀ = b₂ = (k² + ω₀²) / a₀,  b₁ = a₁ = 2 (ω₀² − k²) / a₀,  a₂ = (k² − 2 ζ ω₀ k + ω₀²) / a₀,
    a₀ = k² + 2 ζ ω₀ k + ω₀².
"""

from __future__ import annotations

import math

import numpy as np


class NotchFilter:
    """The notch H(s) above on a vector signal sampled every ``sample_time`` s, one filter per element."""

    def __init__(self, frequency: float, damping: float, sample_time: float) -> None:
        if not sample_time > 0.0:
            raise ValueError(f"notch sample time must be > 0 s, got {sample_time}")
        nyquist = 0.5 / sample_time
        if not 0.0 < frequency < nyquist:
            raise ValueError(
                f"notch frequency must be in (0, {nyquist:g}) Hz (below half the loop rate), got {frequency}"
            )
        if not damping > 0.0:
            raise ValueError(f"notch damping must be > 0, got {damping}")
        self.frequency, self.damping, self.sample_time = float(frequency), float(damping), float(sample_time)
        w = 2.0 * math.pi * frequency
        k = w / math.tan(w * sample_time / 2.0)
        a0 = k * k + 2.0 * damping * w * k + w * w
        self.b = np.array([k * k + w * w, 2.0 * (w * w - k * k), k * k + w * w]) / a0
        self.a = np.array([1.0, 2.0 * (w * w - k * k) / a0, (k * k - 2.0 * damping * w * k + w * w) / a0])
        self._inputs: tuple[np.ndarray, np.ndarray] | None = None
        self._outputs: tuple[np.ndarray, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget the past: the next sample starts the filter at rest on it."""
        self._inputs = self._outputs = None

    def __call__(self, x) -> np.ndarray:
        """The filtered sample for input sample ``x`` (the first one after a reset passes unchanged)."""
        x = np.array(x, dtype=float)
        if self._inputs is None or self._outputs is None:
            # At rest on x: unity DC gain makes x the steady output for a constant x.
            self._inputs, self._outputs = (x.copy(), x.copy()), (x.copy(), x.copy())
        (x1, x2), (y1, y2) = self._inputs, self._outputs
        b, a = self.b, self.a
        y = b[0] * x + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2
        self._inputs, self._outputs = (x, x1), (y, y1)
        return y.copy()

    def gain(self, frequency: float) -> float:
        """|H(e^{jωT})| of the discrete filter at ``frequency`` (Hz)."""
        z = np.exp(-1j * 2.0 * math.pi * frequency * self.sample_time)
        numerator = self.b[0] + self.b[1] * z + self.b[2] * z * z
        denominator = self.a[0] + self.a[1] * z + self.a[2] * z * z
        return float(abs(numerator / denominator))
