"""The paper's published numbers (Tables 5 and 6), the fidelity targets, and its errata.

Values are transcribed from Masuda & Uchiyama (2025), Tables 5-6 (see docs/fidelity.md).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ERRATA",
    "PAPER_ISE",
    "PAPER_MSV",
    "Tolerance",
    "ise_tolerance",
    "msv_tolerance",
]

#: Table 5, ISE: ``PAPER_ISE[controller][condition][output]``.
PAPER_ISE: dict[str, dict[int, dict[str, float]]] = {
    "rpfc": {
        1: {"x": 33.080, "y": 33.276, "z": 149.206, "phi": 0.000, "theta": 0.051, "psi": 0.000},
        2: {"x": 32.633, "y": 33.429, "z": 152.078, "phi": 0.635, "theta": 0.449, "psi": 0.001},
        3: {"x": 35.078, "y": 35.746, "z": 154.495, "phi": 1.372, "theta": 1.066, "psi": 0.008},
    },
    "pfc": {
        1: {"x": 32.195, "y": 32.482, "z": 139.457, "phi": 0.000, "theta": 0.031, "psi": 0.000},
        2: {"x": 66.080, "y": 61.798, "z": 198.890, "phi": 19.341, "theta": 15.249, "psi": 5.464},
        3: {"x": 74.326, "y": 76.418, "z": 180.381, "phi": 14.001, "theta": 11.391, "psi": 2.732},
    },
}

#: Table 6, MSV in (rad/s)^2: ``PAPER_MSV[controller][condition][rotor]``.
PAPER_MSV: dict[str, dict[int, dict[str, float]]] = {
    "rpfc": {
        1: {"omega1": 245167, "omega2": 245167, "omega3": 245167, "omega4": 245167},
        2: {"omega1": 267610, "omega2": 267607, "omega3": 337607, "omega4": 197604},
        3: {"omega1": 243909, "omega2": 243901, "omega3": 243903, "omega4": 243897},
    },
    "pfc": {
        1: {"omega1": 245167, "omega2": 245167, "omega3": 245167, "omega4": 245167},
        2: {"omega1": 267601, "omega2": 267600, "omega3": 337599, "omega4": 197598},
        3: {"omega1": 243893, "omega2": 243890, "omega3": 243890, "omega4": 243887},
    },
}


@dataclass(frozen=True)
class Tolerance:
    """A fidelity target: ``relative`` (fraction) or, for tiny cells, ``absolute``.

    Examples
    --------
    >>> t = Tolerance(relative=0.05)
    >>> str(t), t.accepts(104.0, 100.0), t.accepts(106.0, 100.0)
    ('5 %', True, False)
    >>> str(Tolerance(absolute=0.05))
    '±0.05 abs'
    """

    relative: float | None = None
    absolute: float | None = None

    def accepts(self, ours: float, paper: float) -> bool:
        """Whether ``ours`` meets the target against ``paper``.

        Examples
        --------
        >>> Tolerance(relative=0.01).accepts(101.0, 100.0)
        True
        >>> Tolerance(absolute=0.05).accepts(0.09, 0.031)
        False
        """
        if self.relative is not None:
            return abs(ours - paper) <= self.relative * abs(paper)
        assert self.absolute is not None
        return abs(ours - paper) <= self.absolute

    def __str__(self) -> str:
        if self.relative is not None:
            return f"{100 * self.relative:g} %"
        return f"±{self.absolute:g} abs"


#: Cells printed below this value carry large rounding (0.000-0.051): compared absolutely.
SMALL_CELL = 0.1
#: Absolute tolerance for those small cells (half the threshold).
SMALL_CELL_TOLERANCE = 0.05


def ise_tolerance(controller: str, output: str, paper_value: float) -> Tolerance:
    """The fidelity target of one Table 5 cell (docs/fidelity.md).

    PFC cells >= 0.1 within 1 %; RPFC x, y within 5 %, z within 10 %, attitude cells
    >= 0.1 within 25 %; cells < 0.1 within 0.05 absolute.

    Examples
    --------
    >>> str(ise_tolerance("rpfc", "z", 149.2))
    '10 %'
    """
    if paper_value < SMALL_CELL:
        return Tolerance(absolute=SMALL_CELL_TOLERANCE)
    if controller == "pfc":
        return Tolerance(relative=0.01)
    if output in ("x", "y"):
        return Tolerance(relative=0.05)
    if output == "z":
        return Tolerance(relative=0.10)
    return Tolerance(relative=0.25)


def msv_tolerance() -> Tolerance:
    """Every Table 6 cell within 0.01 %.

    Examples
    --------
    >>> str(msv_tolerance())
    '0.01 %'
    """
    return Tolerance(relative=1e-4)


#: The paper's errata and the reading rpfc implements (docs/readings.md; fitted = reproduces
#: Tables 5-6).
ERRATA: list[tuple[str, str]] = [
    (
        "Eqs. 12, 39, 40: the power of A is printed j-1",
        "A^(i-j) (i.e. sum_j C A^(i-1-j) B (j dt)^p), as in eq. 11",
    ),
    ("Eq. 46, first row: C A^i2", "C A^i1, as in eqs. 48 and 51"),
    (
        "Eq. 37 lost its brackets",
        "z(k+1) = z(k) + S[(A - I) x(k) + B u0(k)], with u0 only (consistent with eqs. 26, 50)",
    ),
    (
        "Eq. 44/51: the sigma reference is garbled",
        "three readings offered (decay, printed, zero); 'zero' (sigma target 0 at the points) "
        "is the paper preset (fitted), 'decay' the default for new designs",
    ),
    (
        "Eq. 83 attributed to R_r",
        "it comes from the third column of R_t with Psi = 0: Phi_c = asin(f_y/F_z), "
        "Theta_c = atan(f_x/f_z)",
    ),
    (
        "Eq. 90 prints c_y cos(w_c t) and +c_z",
        "y_c = c_y (1 - cos(w_c t)) (no 2.5 m step at t = 0) and z_c = -c_z (NED, z down); "
        "as printed, both controllers diverge (scenario 'as-printed-command')",
    ),
    (
        "Table 1 prints w_d = 2 pi / 3",
        "w_d = 2 pi / 10 (fitted: 2 pi / 3 leaves a mean moment over 100 s that Table 6 "
        "does not show)",
    ),
    (
        "Table 4 prints every disturbance component positive",
        "F_d = (d_x, -d_y, d_z), M_d = (d_P, d_Q, -d_R) in the body frame (fitted to Table 6's "
        "rotor pattern and Condition 2 PFC y ISE; as printed gives about 212 instead of 61.8)",
    ),
    (
        "Frames and g are not stated",
        "NED inertial frame (z down), body forward-right-down, thrust along -z_body, "
        "g = 9.80665 m/s^2 (hover MSV 245,167)",
    ),
]
