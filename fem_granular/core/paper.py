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
# Figures 3 and 4 (captions): (a) M_t = 3.5 at the energy inputs of its curves, (b)
# Q_t = 34.99 at the holdups of its curves; section 3: the density peak lies "usually at
# Y_c = 0.7-0.9".
FIG03_MT = 3.5
FIG03_QT_VALUES = (23.32, 34.99, 46.65, 58.31, 69.97)
FIG03_QT = 34.99
FIG03_MT_VALUES = (2.75, 3.5, 4.25, 4.75, 5.5)
FIG03_YC_RANGE = (0.7, 0.9)
# Figure 5 (caption): (a) e_w = 0.5 and 0.97 at (M_t, Q_t) = (4.25, 58.31), a point of its
# own (not point A); (b) M_t = 4.75 at the energy inputs of its curves; (c) Q_t = 104.96 at
# the holdups of its curves, e_w = 0.5 in (b) and (c).
FIG05_POINT = (4.25, 58.31)
FIG05_EW_VALUES = (0.5, 0.97)
FIG05_MT_B = 4.75
FIG05_QT_B_VALUES = (46.65, 58.31, 69.97, 81.63, 104.96)
FIG05_QT_C = 104.96
FIG05_MT_C_VALUES = (2.75, 3.5, 4.25, 4.75, 5.5)
# Figure 6 (section 3): at M_t = 3.5 the profiles at (e_w, Q_t) = (0.97, 23.32) are "the same"
# as at (0.5, 69.97).
FIG06_MT = 3.5
FIG06_ELASTIC = (0.97, 23.32)
FIG06_DISSIPATIVE = (0.5, 69.97)
# Figure 7 (section 3): the two points of the comparison with Richman & Martin (1992), and
# whether Richman's solids fraction has a 'step change' at the free surface there (it
# "varies smoothly to zero" at the second).
FIG07_POINTS = ((5.0, 27.7), (3.0, 19.8))
FIG07_RICHMAN_STEP = {(5.0, 27.7): True, (3.0, 19.8): False}
# Figure 8: the critical values the paper quotes (section 4 text, captions of figures 10 and
# 11): (M_t, Q_t, what happens, the curve of figure 8 that carries it, "Qt" if it is read
# along Q_t at that M_t, "Mt" along M_t at that Q_t).
FIG08_CRITICAL = (
    (4.75, 51.31, "S-C reaches zero (Q_tc1, point B)", "S_zero", "Qt"),
    (4.75, 68.80, "L-C reaches zero (fig 10c b')", "L_zero", "Qt"),
    (4.75, 79.30, "L-C has vanished (fig 10c c')", "only_S", "Qt"),
    (4.75, 114.29, "L-C reappears (fig 10c e')", "only_S", "Qt"),
    (4.75, 126.45, "stationary -> layer mode (Q_tc2, f')", "divide", "Qt"),
    (3.35, 26.24, "L-C reaches zero (fig 10b a')", "L_zero", "Qt"),
    (3.35, 30.32, "L-C = S-C, lower branch (b')", "divide", "Qt"),
    (3.35, 49.56, "L-C = S-C, upper branch (d')", "divide", "Qt"),
    (3.35, 58.31, "S-C has disappeared (f')", "S_boundary", "Qt"),
    (2.75, 15.74, "L-C reaches zero (fig 10a b')", "L_zero", "Qt"),
    (2.75, 46.65, "S-C has blended into L-C (e')", "S_boundary", "Qt"),
    (3.10, 46.67, "S-C is born (fig 11 b')", "S_boundary", "Mt"),
    (3.32, 46.67, "S-C becomes dominant (fig 11 c')", "divide", "Mt"),
    (4.56, 46.67, "dominant reaches zero (fig 11 e')", "S_zero", "Mt"),
)
# Figure 10(b)'s holdup, not a row of figure 8's grid.
FIG10B_MT = 3.35
# Figure 9 (section 5): at A the dominant eigenvalue is the layer mode at K_x = 0; at B it is
# at K_x = 2.2, on the neutral curve (Omega_r about 0); at both, regimes I and III are
# standing waves and II travelling.
POINT_B_K = 2.2
FIG09_REGIMES = ("standing", "travelling", "standing")


# ---- figures 10-19, 22-26 ----------------------------------------------------------------------

# Figure 10 (caption): Q_t of the curves a', b', ... at each M_t.
FIG10_CURVES = {
    2.75: (11.66, 15.74, 29.15, 34.99, 46.65),
    3.35: (26.24, 30.32, 40.82, 49.56, 52.48, 58.31),
    4.75: (51.31, 68.80, 79.30, 99.13, 114.29, 126.45, 134.11),
}
# Figure 10 (section 4 text, paragraphs on 10(a)-(c)): what the paper says of each curve.
FIG10_SAYS = {
    (2.75, 11.66): "growth rate negative for every K_x",
    (2.75, 15.74): "L-C reaches zero (least-stable point)",
    (2.75, 29.15): "unstable, L-C dominant",
    (2.75, 34.99): "unstable, L-C dominant",
    (2.75, 46.65): "S-C has blended into L-C (gone)",
    (3.35, 26.24): "L-C reaches zero",
    (3.35, 30.32): "L-C = S-C",
    (3.35, 40.82): "S-C dominant",
    (3.35, 49.56): "L-C = S-C again (upper branch)",
    (3.35, 52.48): "L-C dominant again",
    (3.35, 58.31): "S-C gone",
    (4.75, 51.31): "S-C reaches zero, S dominant",
    (4.75, 68.80): "L-C also reaches zero, S still dominant",
    (4.75, 79.30): "L-C begins to vanish",
    (4.75, 99.13): "one peak only (no L-C)",
    (4.75, 114.29): "L-C reappears",
    (4.75, 126.45): "L-C catches S-C: layer mode from here",
    (4.75, 134.11): "L-C the only chief",
}
# The curve the text names as the first without a chief ((a): S-C "finally disappears" at
# e'; (b): at f'; (c): L-C "begins to vanish" at c'), as (chief, curve index); and what it
# says of the S-C wavenumber as Q_t rises ((a): "appears at a smaller K_x").
FIG10_VANISH = {2.75: ("S", 4), 3.35: ("S", 5), 4.75: ("L", 2)}
FIG10_S_K = {2.75: "falls"}

# Figure 11 (caption and section 4 text): Q_t, the M_t of the curves, the paper's statement
# of each, and the M_t of its three events (S chief born, S dominant, dominant zero).
FIG11_QT = 46.67
FIG11_SAYS = {
    2.5: "layer mode, L-C the only chief",
    3.1: "S-C newborn",
    3.32: "L-C = S-C (S dominant after)",
    4.0: "stationary mode (S dominant)",
    4.56: "dominant Omega_r reaches zero",
    5.0: "stable",
}
FIG11_EVENTS = {"S_born": 3.1, "S_dominant": 3.32, "neutral": 4.56}

# Figure 12 (section 4, the paragraph on figure 12): its M_t, the set on top at small and
# large M_t, and the M_t where the two chiefs are "of about the same magnitude".
FIG12_MT = (2.75, 3.35, 4.25, 4.75)
FIG12_ON_TOP = {2.75: "L", 4.25: "S", 4.75: "S"}
FIG12_EVEN = 3.35

# Figure 13 (caption and text): the restitution coefficients of its two panels.
FIG13_E_W = (0.5, 0.7, 0.9)
FIG13_E_P = (0.85, 0.9, 0.95)

# Figure 14 (section 4): M_t = 4.75, between Q_tc1 and Q_tc2 (QTC1_MT475, QTC2_MT475 above).
FIG14_MT = 4.75

# Figures 15-19 (captions): K_x of the panels at A and B, the Q_t of the curves and panels.
FIG16_K = (0.1, 0.4, 0.55, 0.8, 2.0, 4.0)
FIG17_K = (0.1, 0.5, 0.7, 0.8, 2.2, 4.0)
FIG18_MT = 3.0
FIG18_QT = (23.32, 29.15, 34.99, 46.65)
FIG19_MT = 4.75
FIG19_QT = (58.31, 68.80, 87.46, 99.13, 110.79, 122.45)

# Figures 22-26 (captions): the standing mode at B and its wavenumber.
K_B = 2.2

# Figure 15 (section 5, the paragraph on figure 15): its statements on the eigenvector at A.
FIG15_SAYS = {
    "T_gt_v": "T_e is larger than v_e",
    "V_smallest": "V_e is the smallest",
    "T_decreases": "|T_e| decreases from bottom to top",
    "v_increases": "|v_e| increases with height",
    "V_zero_at_plate": "V_e is zero at the plate",
    "V_max_at_top": "V_e is maximal at the free surface",
    "U_real_zero": "the real part of U_e is zero",
}
# Figure 18 (section 5): the shape of v_e per curve: a' rises "and changes little beyond",
# b'-d' "a peak in the middle of the bed".
FIG18_SAYS = ("rises, then changes little", "peak in the middle", "peak in the middle",
              "peak in the middle")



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
