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
# Point B's dominant wavenumber: "its dominant eigenvalue occurring at K_x = 2.2" (section 5;
# figures 17 and 22-26 are drawn there). Figure 27 compares the flat neutral point along
# M_t = 4.75 with QTC1_MT475 and this K_x.
K_DOMINANT_B = 2.2
# The paper's conjecture (section 3): the base state at (5.0, 80.0) is unstable "and will
# evolve into a new state in which the solid fraction smoothly approaches zero at the free
# surface" (figure 28 tests it at K_x = 0).
POINT_CONJECTURE = (5.0, 80.0)
# Section 4, on figure 13: "a high value of e_w will destabilize the system" and "e_p has the
# same effect": raising either lowers the onset, dQ_tc/dp < 0 (the sensitivity map).
DESTABILISING = ("e_w", "e_p")
# Section 4: with e_p and e_w equal to 1 "no stable base state can be obtained" (nothing
# dissipates the energy input; the extreme cases).
NO_BASE_STATE_WHEN_ELASTIC = ("e_p", "e_w")
# Appendix B, table 3 (point A, POINT_A): by finite-difference grid intervals n, the bed height
# H in 1e-2 m, then v_0 and T_0* at Y = TABLE3_Y. Table 4 (point B) is withheld from our copy.
TABLE3_Y = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
TABLE3 = {
    10: (0.44016, (0.16762, 0.24738, 0.33773, 0.41033, 0.43415, 0.35048),
         (7.21457, 2.71386, 0.96097, 0.36451, 0.17094, 0.1203)),
    30: (0.43229, (0.16905, 0.2494, 0.34174, 0.4165, 0.44243, 0.36049),
         (7.11055, 2.66821, 0.93267, 0.34787, 0.16041, 0.11204)),
    50: (0.43166, (0.1693, 0.25, 0.34248, 0.41747, 0.44366, 0.3621),
         (7.09243, 2.65923, 0.92812, 0.34552, 0.15899, 0.11075)),
    70: (0.43146, (0.1692, 0.24972, 0.34217, 0.41718, 0.44343, 0.36198),
         (7.10043, 2.66401, 0.92998, 0.34619, 0.15924, 0.11085)),
    100: (0.43137, (0.16921, 0.24973, 0.3422, 0.41725, 0.44354, 0.36216),
          (7.09963, 2.66375, 0.92976, 0.34603, 0.15912, 0.11071)),
}
TABLE4 = None
# Appendix B, table 5 (point A): by K_x, rows (n, grid spacing, Omega_r, |Omega_i|). Table 6
# (point B) is withheld from our copy.
TABLE5 = {
    0.0: [(50, 0.02, 0.00161, 0.0), (100, 0.01, 0.00234, 0.0), (150, 0.0067, 0.00252, 0.0),
          (200, 0.005, 0.00260, 0.0), (250, 0.004, 0.00263, 0.0), (300, 0.0033, 0.00265, 0.0)],
    0.5: [(50, 0.02, -0.12439, 0.07187), (100, 0.01, -0.12401, 0.07408),
          (150, 0.0067, -0.12392, 0.07457), (200, 0.005, -0.12389, 0.07475),
          (250, 0.004, -0.12387, 0.07484), (300, 0.0033, -0.12386, 0.07488)],
}
TABLE6 = None
