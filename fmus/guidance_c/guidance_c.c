/* guidance_c.c: the path-following guidance of fmus/guidance/ (LOS, ALOS, ILOS, ELOS, IELOS)
 * written in plain C, the model of guidance_c.fmu (FMI 2.0 and FMI 3.0 co-simulation through
 * the shared glue of fmus/c_common/).
 *
 * The same model as auh_guidance_model.GuidanceModel, ported operation by operation (the
 * laws of auh_guidance_laws.py, Han's tracking differentiator and the saturation of
 * auh_guidance_td.py, the paths of auh_guidance_paths.py in guidance_c_paths.c), so that the
 * two guidances agree to rounding. Equation numbers are the IELOS paper's; the equations,
 * the corrections of the paper's misprints and the choices are in fmus/guidance/README.md
 * and in the docstrings of those modules, which this file follows line by line:
 *
 *   errors (eq. 2):     x_e = cos(alpha)(x - x_k) + sin(alpha)(y - y_k)
 *                       y_e = -sin(alpha)(x - x_k) + cos(alpha)(y - y_k)
 *   LOS (eq. 30):       psi_d = alpha + atan(-y_e/Delta)
 *   ALOS/ELOS/IELOS:    psi_d = alpha + atan(-y_e/Delta - beta_hat)      (eqs. 31, 13)
 *   ILOS:               psi_d = alpha - atan((y_e + sigma y_int)/Delta)  (Caharija 2016)
 *   ESO (eq. 8):        p_dot = -k p - k^2 y_e - k (U sin(psi_ref - alpha) - alpha_dot x_e),
 *                       g_hat = p + k y_e, beta_eso = g_hat / D, D = U cos(psi_ref - alpha)
 *                       with |D| raised to eso_min_denominator (sign kept, sign(0) = +1)
 *   TD (eqs. 9-10):     Han's fhan; saturation (eq. 12) at beta_max
 *   path speed (14):    u_p = U cos(psi_d - alpha) + kappa x_e, w_dot = u_p / |p_k'(w)|
 *
 * Integration: explicit Euler, n = ceil(h/dt_internal - 1e-9) equal sub-steps (at least one
 * for h > 0), inputs held; every sub-step evaluates the law from the states at its start and
 * advances all states together; the outputs are evaluated from the final states.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu_instance.h"
#include "fmu_math.h"
#include "fmu_model.h"
#include "guidance_c_paths.h"

/* The port covers exactly the Python guidance's table: a variable added to or removed from
 * fmus/guidance/auh_guidance_interface.py stops the build until this file follows. */
COMPILE_TIME_CHECK(interface_has_17_parameters, FMU_PARAMETER_COUNT == 17);
COMPILE_TIME_CHECK(interface_has_5_inputs, FMU_INPUT_COUNT == 5);
COMPILE_TIME_CHECK(interface_has_14_outputs, FMU_OUTPUT_COUNT == 14);
COMPILE_TIME_CHECK(interface_has_7_states, FMU_LOCAL_COUNT == 7);
COMPILE_TIME_CHECK(interface_has_2_integers_1_string, FMU_INTEGER_COUNT == 2
                                                      && FMU_STRING_COUNT == 1);

/* Python's math.pi, the double nearest to pi (C99 has no M_PI). */
static const double PI = 3.141592653589793;
/* h = n dt_internal up to rounding gives n sub-steps, not n + 1 (_SUBSTEP_ROUNDING) */
static const double SUBSTEP_ROUNDING = 1e-9;
/* Explicit Euler on z_dot = -c z is stable only for c dt < 2 (_EULER_STABILITY_LIMIT). */
static const double EULER_STABILITY_LIMIT = 2.0;
/* More Euler (times TD) sub-steps than this in one doStep are refused rather than run for
 * hours (the Python model has no limit). */
static const double MAX_SUBSTEPS = 1e9;

/* The law codes of auh_guidance_laws.GuidanceLaw. */
enum { LOS = 0, ALOS = 1, ILOS = 2, ELOS = 3, IELOS = 4, LAW_COUNT = 5 };

typedef struct {
    Path path;
    PathScratch scratch;
} Workspace;

/* The parameters as the model uses them (GuidanceModel._refresh_tunables). */
typedef struct {
    int law, eso_heading;
    double Delta, kappa, l_alos, sigma_ilos, k_eso, r_td, h_td, beta_max, U_ref, z_ref;
    double eso_min_denominator, dt_internal, td_step;
} Settings;

/* The inputs, held over a communication step (HeldInputs). */
typedef struct {
    double x, y, psi;  /* [m], [m], [rad] */
    double U;          /* speed over ground sqrt(u^2 + v^2) [m/s] */
} HeldInputs;

/* The states (auh_guidance_interface locals). */
typedef struct {
    double w, beta_alos, y_int, p_eso, td_v1, td_v2, los_angle_prev;
} States;

/* Everything the states' rates and the outputs need at one instant (Evaluation). */
typedef struct {
    double x_k, y_k, alpha, x_e, y_e, los_angle, beta_used, beta_eso, g_hat, u_p, w_dot,
        alpha_dot;
} Evaluation;

/* ------------------------------------------------------------------------------------------
 * auh_guidance_laws and auh_guidance_td
 * ---------------------------------------------------------------------------------------- */

/* Angle wrapped to (-pi, pi] (wrap_to_pi: the IEEE remainder, then -pi moved to pi). */
static double wrap_to_pi(double angle)
{
    double wrapped = remainder(angle, 2.0 * PI);
    if (wrapped <= -PI)
        wrapped += 2.0 * PI;
    return wrapped;
}

static double eso_beta_estimate(double g_hat, double U, double heading_angle,
                                double min_denominator)
{
    double denominator = U * cos(heading_angle);
    if (denominator >= 0.0) {
        if (denominator < min_denominator)
            denominator = min_denominator;
    } else if (denominator > -min_denominator) {
        denominator = -min_denominator;
    }
    return g_hat / denominator;
}

static double sign(double x) { return x > 0.0 ? 1.0 : x < 0.0 ? -1.0 : 0.0; }

/* Han's switching function fsg(x, d) = (sign(x + d) - sign(x - d)) / 2. */
static double fsg(double x, double d) { return (sign(x + d) - sign(x - d)) * 0.5; }

/* Han's time-optimal synthesis function (eq. 10 corrected; auh_guidance_td.fhan). */
static double fhan(double x1, double x2, double r, double h0)
{
    double d = r * h0 * h0;
    double a0 = h0 * x2;
    double y = x1 + a0;
    double a1 = sqrt(d * (d + 8.0 * fabs(y)));
    double a2 = a0 + sign(y) * (a1 - d) * 0.5;
    double fsg_y = fsg(y, d);
    double a = (a0 + y) * fsg_y + a2 * (1.0 - fsg_y);
    double fsg_a = fsg(a, d);
    return -r * (a / d) * fsg_a - r * sign(a) * (1.0 - fsg_a);
}

/* sat(x) of eq. 12 at +-limit. */
static double sat(double x, double limit)
{
    if (x >= limit)
        return limit;
    if (x <= -limit)
        return -limit;
    return x;
}

/* ------------------------------------------------------------------------------------------
 * Parameters (check_parameter, _check_combination)
 * ---------------------------------------------------------------------------------------- */

/* The lower bound of a Real parameter (_REAL_LOWER_BOUNDS); 0: any finite value. */
static int real_lower_bound(unsigned vr, int *strict)
{
    switch (vr) {
    case VR_Delta: case VR_k_eso: case VR_r_td: case VR_h_td: case VR_beta_max:
    case VR_dt_internal: case VR_eso_min_denominator:
        *strict = 1;
        return 1;
    case VR_kappa: case VR_l_alos: case VR_sigma_ilos: case VR_U_ref: case VR_td_step:
        *strict = 0;
        return 1;
    default:  /* z_ref, w0 */
        return 0;
    }
}

/* check_parameter of one Integer or Real parameter: 0, or 1 with the message. */
static int check_number(unsigned vr, double value, char *message, size_t size)
{
    const char *name = FMU_VARIABLES[vr].name;
    char text[40];
    int strict;
    if (vr == VR_law || vr == VR_eso_heading) {
        int count = vr == VR_law ? LAW_COUNT : 2;
        if (value >= 0.0 && value < count)
            return 0;
        snprintf(message, size, "parameter %s = %d: must be one of %s", name, (int)value,
                 vr == VR_law ? "0, 1, 2, 3, 4" : "0, 1");
        return 1;
    }
    fmu_format_real(value, text);
    if (!isfinite(value)) {
        snprintf(message, size, "parameter %s = %s: must be finite", name, text);
        return 1;
    }
    if (!real_lower_bound(vr, &strict))
        return 0;
    if (strict && value <= 0.0) {
        snprintf(message, size, "parameter %s = %s: must be > 0.0", name, text);
        return 1;
    }
    if (!strict && value < 0.0) {
        snprintf(message, size, "parameter %s = %s: must be >= 0.0", name, text);
        return 1;
    }
    return 0;
}

static int check_combination(const double *v, char *message, size_t size)
{
    static const unsigned RATES[2] = {VR_k_eso, VR_kappa};
    char value[40], dt[40];
    int k;
    fmu_format_real(v[VR_dt_internal], dt);
    if (v[VR_td_step] > v[VR_dt_internal]) {
        fmu_format_real(v[VR_td_step], value);
        snprintf(message, size, "parameter td_step = %s: must be 0 or <= dt_internal = %s",
                 value, dt);
        return 1;
    }
    for (k = 0; k < 2; ++k) {
        const char *name = FMU_VARIABLES[RATES[k]].name;
        if (v[RATES[k]] * v[VR_dt_internal] >= EULER_STABILITY_LIMIT) {
            fmu_format_real(v[RATES[k]], value);
            snprintf(message, size, "parameter %s = %s: %s * dt_internal must be < 2.0 "
                     "(explicit Euler stability; dt_internal = %s)", name, value, name, dt);
            return 1;
        }
    }
    return 0;
}

static Settings settings_of(const double *v)
{
    Settings s;
    s.law = (int)v[VR_law];
    s.eso_heading = (int)v[VR_eso_heading];
    s.Delta = v[VR_Delta];
    s.kappa = v[VR_kappa];
    s.l_alos = v[VR_l_alos];
    s.sigma_ilos = v[VR_sigma_ilos];
    s.k_eso = v[VR_k_eso];
    s.r_td = v[VR_r_td];
    s.h_td = v[VR_h_td];
    s.beta_max = v[VR_beta_max];
    s.U_ref = v[VR_U_ref];
    s.z_ref = v[VR_z_ref];
    s.eso_min_denominator = v[VR_eso_min_denominator];
    s.dt_internal = v[VR_dt_internal];
    s.td_step = v[VR_td_step];
    return s;
}

/* ------------------------------------------------------------------------------------------
 * The model (GuidanceModel)
 * ---------------------------------------------------------------------------------------- */

/* GuidanceModel._evaluate: the path point, the errors, the law. */
static Evaluation evaluate(const Settings *s, const Path *path, const HeldInputs *held,
                           const States *x)
{
    Evaluation e;
    PathPoint point = path_evaluate(path, x->w);
    double dx, dy, cos_alpha, sin_alpha, heading_angle;
    double Delta = s->Delta, U = held->U;
    e.x_k = point.x_k;
    e.y_k = point.y_k;
    e.alpha = atan2(point.dy_k, point.dx_k);
    dx = held->x - point.x_k;
    dy = held->y - point.y_k;
    cos_alpha = cos(e.alpha);
    sin_alpha = sin(e.alpha);
    e.x_e = cos_alpha * dx + sin_alpha * dy;
    e.y_e = -sin_alpha * dx + cos_alpha * dy;
    e.beta_eso = 0.0;
    e.g_hat = 0.0;
    if (s->law == LOS) {
        e.beta_used = 0.0;
        e.los_angle = atan(-e.y_e / Delta);
    } else if (s->law == ALOS) {
        e.beta_used = x->beta_alos;
        e.los_angle = atan(-e.y_e / Delta - e.beta_used);
    } else if (s->law == ILOS) {
        e.beta_used = s->sigma_ilos * x->y_int / Delta;
        e.los_angle = -atan((e.y_e + s->sigma_ilos * x->y_int) / Delta);
    } else if (s->law == ELOS) {
        /* psi_d depends on beta_hat here, so the division uses psi_d of the previous step */
        e.g_hat = x->p_eso + s->k_eso * e.y_e;
        heading_angle = s->eso_heading == 0 ? x->los_angle_prev : held->psi - e.alpha;
        e.beta_eso = eso_beta_estimate(e.g_hat, U, heading_angle, s->eso_min_denominator);
        e.beta_used = e.beta_eso;
        e.los_angle = atan(-e.y_e / Delta - e.beta_used);
    } else {  /* IELOS: psi_d uses the saturated TD output, so the current psi_d is known */
        e.beta_used = sat(x->td_v1, s->beta_max);
        e.los_angle = atan(-e.y_e / Delta - e.beta_used);
        e.g_hat = x->p_eso + s->k_eso * e.y_e;
        heading_angle = s->eso_heading == 0 ? e.los_angle : held->psi - e.alpha;
        e.beta_eso = eso_beta_estimate(e.g_hat, U, heading_angle, s->eso_min_denominator);
    }
    e.u_p = U * cos(e.los_angle) + s->kappa * e.x_e;
    e.w_dot = e.u_p / fmu_hypot(point.dx_k, point.dy_k);
    e.alpha_dot = e.w_dot * point.dalpha_dw;
    return e;
}

static HeldInputs held_inputs(const double *v)
{
    HeldInputs held;
    held.x = v[VR_x];
    held.y = v[VR_y];
    held.psi = v[VR_psi];
    held.U = fmu_hypot(v[VR_u], v[VR_v]);
    return held;
}

static States states_of(const double *v)
{
    States x;
    x.w = v[VR_w];
    x.beta_alos = v[VR_beta_alos];
    x.y_int = v[VR_y_int];
    x.p_eso = v[VR_p_eso];
    x.td_v1 = v[VR_td_v1];
    x.td_v2 = v[VR_td_v2];
    x.los_angle_prev = v[VR_los_angle_prev];
    return x;
}

static void store_states(double *v, const States *x)
{
    v[VR_w] = x->w;
    v[VR_beta_alos] = x->beta_alos;
    v[VR_y_int] = x->y_int;
    v[VR_p_eso] = x->p_eso;
    v[VR_td_v1] = x->td_v1;
    v[VR_td_v2] = x->td_v2;
    v[VR_los_angle_prev] = x->los_angle_prev;
}

/* GuidanceModel._update_outputs */
static void update_outputs(double *v, const Settings *s, const Evaluation *e, const States *x)
{
    v[VR_psi_d] = wrap_to_pi(e->alpha + e->los_angle);
    v[VR_U_d] = s->U_ref;
    v[VR_z_d] = s->z_ref;
    v[VR_x_e] = e->x_e;
    v[VR_y_e] = e->y_e;
    v[VR_beta_hat] = e->beta_used;
    v[VR_alpha] = wrap_to_pi(e->alpha);
    v[VR_w_path] = x->w;
    v[VR_x_p] = e->x_k;
    v[VR_y_p] = e->y_k;
    v[VR_beta_eso] = e->beta_eso;
    v[VR_beta_td] = x->td_v1;
    v[VR_g_hat] = e->g_hat;
    v[VR_u_p] = e->u_p;
}

/* n = ceil(h/dt - 1e-9) (substep_count). */
static double substep_count(double h, double dt) { return ceil(h / dt - SUBSTEP_ROUNDING); }

/* GuidanceModel._integrate: `substeps` explicit-Euler sub-steps of dt [s], every state from
 * its value at the start of the sub-step. */
static void integrate(const Settings *s, const Path *path, const HeldInputs *held, States *x,
                      double dt, double substeps, double td_substeps)
{
    double td_dt = dt / td_substeps, n, m;
    int use_desired_heading = s->eso_heading == 0;
    for (n = 0.0; n < substeps; n += 1.0) {
        Evaluation now = evaluate(s, path, held, x);
        double y_e = now.y_e, shifted;
        x->w += dt * now.w_dot;
        if (s->law == ALOS) {
            shifted = y_e + s->Delta * x->beta_alos;
            x->beta_alos += dt * (s->l_alos * held->U * s->Delta * y_e
                                  / sqrt(s->Delta * s->Delta + shifted * shifted));
        } else if (s->law == ILOS) {
            shifted = y_e + s->sigma_ilos * x->y_int;
            x->y_int += dt * (s->Delta * y_e / (s->Delta * s->Delta + shifted * shifted));
        } else if (s->law >= ELOS) {
            double k = s->k_eso;
            double heading_angle = use_desired_heading ? now.los_angle : held->psi - now.alpha;
            x->p_eso += dt * (-k * x->p_eso - k * k * y_e
                              - k * (held->U * sin(heading_angle) - now.alpha_dot * now.x_e));
            if (s->law == IELOS) {
                for (m = 0.0; m < td_substeps; m += 1.0) {  /* the ESO estimate held */
                    double fh = fhan(x->td_v1 - now.beta_eso, x->td_v2, s->r_td, s->h_td);
                    double v1 = x->td_v1 + td_dt * x->td_v2;
                    x->td_v2 = x->td_v2 + td_dt * fh;
                    x->td_v1 = v1;
                }
            } else {
                x->los_angle_prev = now.los_angle;
            }
        }
    }
}

/* ------------------------------------------------------------------------------------------
 * The model API of fmu_model.h
 * ---------------------------------------------------------------------------------------- */
size_t model_workspace_size(void) { return sizeof(Workspace); }

/* GuidanceModel.__init__'s checks: every parameter in table order, then the combinations;
 * the path is parsed into the workspace. */
int model_prepare(const FmuValues *v, void *workspace, char *message, size_t size)
{
    Workspace *space = (Workspace *)workspace;
    unsigned vr;
    for (vr = 0; vr < FMU_VARIABLE_COUNT; ++vr) {
        const FmuVariable *variable = &FMU_VARIABLES[vr];
        if (variable->causality != FMU_CAUSALITY_PARAMETER)
            continue;
        if (vr == VR_path) {
            if (path_parse(v->strings[variable->string_slot], &space->path, &space->scratch,
                           message, size))
                return 1;
        } else if (check_number(vr, v->values[vr], message, size)) {
            return 1;
        }
    }
    return check_combination(v->values, message, size);
}

/* GuidanceModel.start: w = w0; beta_alos = y_int = 0; TD at rest; p(0) = -k_eso y_e(0), so
 * that g_hat(0) = 0; los_angle_prev from the evaluation at the start. */
void model_start(FmuValues *values, void *workspace)
{
    const Path *path = &((Workspace *)workspace)->path;
    double *v = values->values;
    Settings s = settings_of(v);
    HeldInputs held = held_inputs(v);
    States x;
    Evaluation e;
    memset(&x, 0, sizeof x);
    x.w = v[VR_w0];
    e = evaluate(&s, path, &held, &x);  /* with zero states: y_e does not depend on them */
    x.p_eso = -s.k_eso * e.y_e;
    x.los_angle_prev = 0.0;
    e = evaluate(&s, path, &held, &x);
    x.los_angle_prev = e.los_angle;
    store_states(v, &x);
    update_outputs(v, &s, &e, &x);
}

/* GuidanceModel.step */
int model_step(FmuValues *values, void *workspace, double h, char *message, size_t size)
{
    const Path *path = &((Workspace *)workspace)->path;
    double *v = values->values;
    Settings s = settings_of(v);
    HeldInputs held = held_inputs(v);
    States x = states_of(v);
    Evaluation e;
    double substeps = 0.0, td_substeps = 1.0, dt = 0.0;
    if (h > 0.0) {
        substeps = substep_count(h, s.dt_internal);
        if (substeps < 1.0)
            substeps = 1.0;
        dt = h / substeps;
    }
    if (s.law == IELOS && s.td_step > 0.0) {
        td_substeps = substep_count(dt, s.td_step);
        if (td_substeps < 1.0)
            td_substeps = 1.0;
    }
    if (substeps * td_substeps > MAX_SUBSTEPS) {
        char text[40];
        fmu_format_real(h, text);
        snprintf(message, size, "h = %s s needs %.0f sub-steps of dt_internal (and td_step): "
                 "too many", text, substeps * td_substeps);
        return 1;
    }
    integrate(&s, path, &held, &x, dt, substeps, td_substeps);
    e = evaluate(&s, path, &held, &x);
    store_states(v, &x);
    update_outputs(v, &s, &e, &x);
    return 0;
}
