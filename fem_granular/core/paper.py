"""The paper's reference points and the numbers it quotes, in one place (scenes, studies,
tests and benchmarks read them here; nothing else defines them).

Each quoted value is the paper's, with where it is printed; our numbers are computed by the
studies and compared against these, never the other way round.
"""

from __future__ import annotations

# Reference points (M_t, Q_t): A, the layer mode dominant (table 3, table 5); B, the
# least-stable stationary mode, dominant near K_x = 2.2 (table 4, table 6).
POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)
# Critical values along M_t = 4.75 (section 4): the S-C eigenvalue reaches zero at Q_tc1 and
# the stationary mode becomes a layer mode at Q_tc2.
QTC1_MT475 = 51.31
QTC2_MT475 = 126.45

# ---- base state and figures 2-9, 20-21 (quoted values of those scenes) ------------------------


# ---- figures 10-19, 22-26 ----------------------------------------------------------------------


# ---- figures 27-28, sensitivities, work-precision and tables 3-6, extreme cases ------------------
