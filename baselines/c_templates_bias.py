"""The bias filter's pieces of the C templates (``pushbench export-c --filter fixed_point_bias``).

:data:`BIAS_FILTER_PIECES` fills the filter placeholders of
:data:`~pushbench.baselines.c_templates.HEADER_TEMPLATE` and ``SOURCE_TEMPLATE`` with
:class:`~pushbench.envs.sensing.bias_filter.FixedPointBiasKalmanFilter`'s update
(``gain="integer"``), in the order of its ``_step``: a bias state per axis in the state struct
and the output, and per axis the predict, the rounded bias shift, the measurement, the two
innovations and one rounding shift per gain entry. Every value is ``int32_t``: the bias
filter's overflow proof bounds each of them (``worst_case``, printed in the header) inside
int32 for every input in the ADC range. The shifts go through the template's floor helper
(``fshr32``), the predict's division through ``floor_div32``, as for the paper filter.
"""

from __future__ import annotations

__all__ = ["BIAS_FILTER_PIECES"]

BIAS_FILTER_PIECES: dict[str, str] = {
    "FILTER_INTRO": """\
 * The fixed-point Kalman filter (Radkhah et al., CLAWAR 2010, section 2.3) with a gyro-bias
 * state per axis (pushbench.envs.sensing.bias_filter.FixedPointBiasKalmanFilter) and the
 * instability classifier (section 3) of pushbench, integer only: bit-identical to
 * pushbench.baselines.integer_classifier.IntegerDetector(filter="fixed_point_bias") with
 * the same parameters.
""",
    "UNITS_FILTER": """\
 *   bias     gyro-bias state, state counts * 2^@SB@ (@BIAS_SCALE@ counts = 1 rad/s);
 *           omega is the bias-corrected rate.
""",
    "HEADER_DEFINES": """\
#define PUSHBENCH_HAS_BIAS 1
#define PUSHBENCH_BIAS_SHIFT @SB@
""",
    "STATE_FILTER": """\
    int32_t bias[2];    /* filter gyro-bias state, state counts * 2^@SB@ */
    int64_t neutral[2]; /* adaptive neutral N_L, state counts * 2^@NEUTRAL_BITS@ */
""",
    "OUTPUT_FILTER": "    int32_t bias[2];\n",
    "FILTER_DEFINES": """\
/* filter (pushbench.envs.sensing.bias_filter, gain="integer"): angle, rate, gyro bias;
   gain entry Kij (row i: angle, rate, bias; column j: angle, rate innovation) is applied
   as (Kij * y_j + HALFij) >> Bij */
#define FDT @FDT@
#define HALF_FDT @HALF_FDT@
#define OMEGA_SCALE @OMEGA_SCALE@
#define C_Q @C_Q@
#define HALF_C @HALF_C@
#define BC @BC@
#define SB @SB@
#define HALF_SB @HALF_SB@
#define K00 @K00@
#define HALF00 @HALF00@
#define B00 @B00@
#define K01 @K01@
#define HALF01 @HALF01@
#define B01 @B01@
#define K10 @K10@
#define HALF10 @HALF10@
#define B10 @B10@
#define K11 @K11@
#define HALF11 @HALF11@
#define B11 @B11@
#define K20 @K20@
#define HALF20 @HALF20@
#define B20 @B20@
#define K21 @K21@
#define HALF21 @HALF21@
#define B21 @B21@
#define TILT_OFF_ROLL @TILT_OFF_ROLL@
#define TILT_OFF_PITCH @TILT_OFF_PITCH@
#define RATE_OFF_ROLL @RATE_OFF_ROLL@
#define RATE_OFF_PITCH @RATE_OFF_PITCH@
""",
    "INIT_FILTER": "        s->bias[i] = 0;\n",
    # The bias filter's proven state bounds are larger (16x the paper filter's at the
    # defaults): L still fits int32,
    # but the neutral N = L * 2^NEUTRAL_BITS needs int64 (IntegerInstabilityClassifier's
    # neutral_int64, whose proof bounds it there). Same values as int32 wherever both fit.
    "NEUTRAL_T": "int64_t",
    "NEUTRAL_UPDATE": """\
        s->neutral[i] += step;
        o.neutral[i] = s->neutral[i];
        o.deviation[i] =
            o.L[i] - (int32_t)fshr64(s->neutral[i] + (INT64_C(1) << (NEUTRAL_BITS - 1)),
                                     NEUTRAL_BITS);
""",
    "FILTER_LOOP": """\
    for (i = 0; i < 2; ++i) {
        int32_t phi = s->phi[i], omega = s->omega[i], bias = s->bias[i];
        int32_t phi_prior = phi + floor_div32(omega + HALF_FDT, FDT);
        int32_t bias_s = fshr32(bias + HALF_SB, SB); /* the bias in state units, rounded */
        int32_t phi_meas = fshr32(tilt[i] * C_Q + HALF_C, BC);
        int32_t y_phi = phi_meas - phi_prior;
        int32_t y_omega = rate[i] * OMEGA_SCALE - omega - bias_s;
        int32_t c0 = fshr32(K00 * y_phi + HALF00, B00) + fshr32(K01 * y_omega + HALF01, B01);
        int32_t c1 = fshr32(K10 * y_phi + HALF10, B10) + fshr32(K11 * y_omega + HALF11, B11);
        int32_t c2 = fshr32(K20 * y_phi + HALF20, B20) + fshr32(K21 * y_omega + HALF21, B21);
        s->phi[i] = phi_prior + c0;
        s->omega[i] = omega + c1;
        s->bias[i] = bias + c2;
        o.phi[i] = s->phi[i];
        o.omega[i] = s->omega[i];
        o.bias[i] = s->bias[i];
    }
""",
}
