/* guidance_c.c: the path-following guidance of fmus/guidance/ (LOS, ALOS, ILOS, ELOS, IELOS,
 * COLOS)
 * written in plain C, the model of guidance_c.fmu (FMI 2.0 and FMI 3.0 co-simulation through
 * the shared glue of fmus/c_common/).
 *
 * The same model as auh_guidance_model.GuidanceModel, ported operation by operation (the
 * laws of auh_guidance_laws.py, Han's tracking differentiator and the saturation of
 * auh_guidance_td.py, COLOS of auh_guidance_colos.py (its equations C1-C7 are in that module's
 * docstring), the paths of auh_guidance_paths.py in guidance_c_paths.c), so that the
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
 *   COLOS:              chi_d = alpha - atan((y_e + y_trim)/Delta), its rate, the current
 *                       observer on m dV/dt = tau_X e(psi) - D (V - V_c), the heading of
 *                       T = m a_d + D V_r, r_d the rate of psi_d over the step; u_p from the
 *                       velocity over ground, max(0, V.t + kappa x_e)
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
COMPILE_TIME_CHECK(interface_has_27_parameters, FMU_PARAMETER_COUNT == 27);
COMPILE_TIME_CHECK(interface_has_6_inputs, FMU_INPUT_COUNT == 6);
COMPILE_TIME_CHECK(interface_has_17_outputs, FMU_OUTPUT_COUNT == 17);
COMPILE_TIME_CHECK(interface_has_14_states, FMU_LOCAL_COUNT == 14);
COMPILE_TIME_CHECK(interface_has_3_integers_1_string, FMU_INTEGER_COUNT == 3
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
enum { LOS = 0, ALOS = 1, ILOS = 2, ELOS = 3, IELOS = 4, COLOS = 5, LAW_COUNT = 6 };

typedef struct {
    Path path;
    PathScratch scratch;
} Workspace;

/* The parameters as the model uses them (GuidanceModel._refresh_tunables). */
typedef struct {
    int law, eso_heading, current_observer;
    double Delta, kappa, l_alos, sigma_ilos, k_eso, r_td, h_td, beta_max, U_ref, z_ref;
    double eso_min_denominator, dt_internal, td_step;
    double model_mass, model_drag_linear, model_drag_quadratic;  /* COLOS (VehicleModel) */
    double observer_bandwidth, current_max, k_trim, trim_gate, r_d_max, acceleration_filter;
} Settings;

/* The inputs, held over a communication step (HeldInputs). */
typedef struct {
    double x, y, psi;  /* [m], [m], [rad] */
    double U;          /* speed over ground sqrt(u^2 + v^2) [m/s] */
    double u, v;       /* velocity over ground, body axes [m/s] */
    double tau_X;      /* surge force [N] (COLOS's observer) */
} HeldInputs;

/* The states (auh_guidance_interface locals); the last six are COLOS's (ColosStates). */
typedef struct {
    double w, beta_alos, y_int, p_eso, td_v1, td_v2, los_angle_prev;
    double observer_north, observer_east, current_north, current_east, y_trim,
        along_acceleration;
} States;

/* Everything the states' rates and the outputs need at one instant (Evaluation); the rates
 * of COLOS's states last (ColosRates; 0 for the other laws). */
typedef struct {
    double x_k, y_k, alpha, x_e, y_e, los_angle, beta_used, beta_eso, g_hat, u_p, w_dot,
        alpha_dot;
    double rate_observer_north, rate_observer_east, rate_current_north, rate_current_east,
        rate_y_trim, rate_along_acceleration;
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
 * auh_guidance_colos (the equations C1-C7 of its docstring)
 * ---------------------------------------------------------------------------------------- */

/* CourseCommand: the desired course over ground [rad] and its rate [rad/s] (C1, C3). */
typedef struct {
    double chi_d, chi_d_dot;
} CourseCommand;

/* trim_rate (C2): k_trim y_e / (1 + (y_e / y_gate)^2) [m/s]. */
static double trim_rate(double y_e, double k_trim, double trim_gate)
{
    double ratio = y_e / trim_gate;
    return k_trim * y_e / (1.0 + ratio * ratio);
}

/* course_command (C1, C3). */
static CourseCommand course_command(double alpha, double curvature, double along, double y_e,
                                    double y_e_dot, double y_trim, double y_trim_dot,
                                    double Delta)
{
    CourseCommand command;
    double shifted = y_e + y_trim;
    double denominator = Delta * Delta + shifted * shifted;
    command.chi_d = alpha - atan(shifted / Delta);
    command.chi_d_dot = curvature * along - Delta * (y_e_dot + y_trim_dot) / denominator;
    return command;
}

/* heading_for_course (C6): the heading of the thrust T = m a_d + D(|V_r|) V_r. */
static double heading_for_course(const CourseCommand *command, double ground_speed,
                                 double current_north, double current_east,
                                 double along_acceleration, const Settings *s)
{
    double cos_chi = cos(command->chi_d), sin_chi = sin(command->chi_d);
    double water_north = ground_speed * cos_chi - current_north;
    double water_east = ground_speed * sin_chi - current_east;
    double damping = s->model_drag_linear
                     + s->model_drag_quadratic * fmu_hypot(water_north, water_east);
    double turn = s->model_mass * ground_speed * command->chi_d_dot;
    double speed_up = s->model_mass * along_acceleration;
    double thrust_north = speed_up * cos_chi - turn * sin_chi + damping * water_north;
    double thrust_east = speed_up * sin_chi + turn * cos_chi + damping * water_east;
    if (thrust_north == 0.0 && thrust_east == 0.0)
        return command->chi_d;
    return atan2(thrust_east, thrust_north);
}

/* water_velocity: V - V_c_hat into *water_north, *water_east [m/s], and returns its drag
 * coefficient D(|V - V_c_hat|) of C4 [N.s/m]. */
static double water_velocity(const Settings *s, const States *x, double north, double east,
                             double *water_north, double *water_east)
{
    *water_north = north - x->current_north;
    *water_east = east - x->current_east;
    return s->model_drag_linear
           + s->model_drag_quadratic * fmu_hypot(*water_north, *water_east);
}

/* along_track_acceleration (C6a): C4's acceleration along e(chi_d) [m/s^2]. */
static double along_track_acceleration(const Settings *s, const HeldInputs *held,
                                       const States *x, double north, double east,
                                       double chi_d)
{
    double water_north, water_east;
    double damping = water_velocity(s, x, north, east, &water_north, &water_east);
    return ((held->tau_X * cos(held->psi) - damping * water_north) * cos(chi_d)
            + (held->tau_X * sin(held->psi) - damping * water_east) * sin(chi_d))
           / s->model_mass;
}

/* observer_rates (C5), into the rates of e; the velocity over ground (north, east) [m/s]. */
static void observer_rates(const Settings *s, const HeldInputs *held, const States *x,
                           double north, double east, Evaluation *e)
{
    double water_north, water_east;
    double damping = water_velocity(s, x, north, east, &water_north, &water_east);
    double error_north = north - x->observer_north;
    double error_east = east - x->observer_east;
    double velocity_gain = 2.0 * s->observer_bandwidth;
    double current_gain = s->observer_bandwidth * s->observer_bandwidth * s->model_mass
                          / damping;
    double inverse_mass = 1.0 / s->model_mass;
    e->rate_observer_north = (held->tau_X * cos(held->psi) - damping * water_north)
                             * inverse_mass + velocity_gain * error_north;
    e->rate_observer_east = (held->tau_X * sin(held->psi) - damping * water_east)
                            * inverse_mass + velocity_gain * error_east;
    e->rate_current_north = current_gain * error_north;
    e->rate_current_east = current_gain * error_east;
}

/* bounded_current: the estimate projected into |V_c_hat| <= current_max. */
static void bound_current(double *north, double *east, double current_max)
{
    double speed = fmu_hypot(*north, *east), scale;
    if (speed <= current_max)
        return;
    scale = current_max / speed;
    *north = *north * scale;
    *east = *east * scale;
}

/* rate_feedforward (C7): the wrapped change of psi_d over h, bounded by r_max. */
static double rate_feedforward(double heading, double previous_heading, double h, double r_max)
{
    double rate = remainder(heading - previous_heading, 2.0 * PI) / h;
    if (rate > r_max)
        return r_max;
    if (rate < -r_max)
        return -r_max;
    return rate;
}

/* ------------------------------------------------------------------------------------------
 * Parameters (check_parameter, _check_combination)
 * ---------------------------------------------------------------------------------------- */

/* The lower bound of a Real parameter (_REAL_LOWER_BOUNDS); 0: any finite value. */
static int real_lower_bound(unsigned vr, int *strict)
{
    switch (vr) {
    case VR_Delta: case VR_k_eso: case VR_r_td: case VR_h_td: case VR_beta_max:
    case VR_dt_internal: case VR_eso_min_denominator: case VR_model_drag_linear:
    case VR_observer_bandwidth: case VR_current_max: case VR_trim_gate:
    case VR_acceleration_filter:
        *strict = 1;
        return 1;
    case VR_kappa: case VR_l_alos: case VR_sigma_ilos: case VR_U_ref: case VR_td_step:
    case VR_model_mass: case VR_model_drag_quadratic: case VR_k_trim: case VR_r_d_max:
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
    if (vr == VR_law || vr == VR_eso_heading || vr == VR_current_observer) {
        int count = vr == VR_law ? LAW_COUNT : 2;
        if (value >= 0.0 && value < count)
            return 0;
        snprintf(message, size, "parameter %s = %d: must be one of %s", name, (int)value,
                 vr == VR_law ? "0, 1, 2, 3, 4, 5" : "0, 1");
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
    /* the rate each gain sets: k_eso and kappa their own, the observer's velocity gain 2 w_o */
    static const unsigned RATES[3] = {VR_k_eso, VR_kappa, VR_observer_bandwidth};
    static const double FACTORS[3] = {1.0, 1.0, 2.0};
    static const char *const LABELS[3] = {"k_eso", "kappa", "2 observer_bandwidth"};
    char value[40], dt[40];
    int k;
    fmu_format_real(v[VR_dt_internal], dt);
    if (v[VR_td_step] > v[VR_dt_internal]) {
        fmu_format_real(v[VR_td_step], value);
        snprintf(message, size, "parameter td_step = %s: must be 0 or <= dt_internal = %s",
                 value, dt);
        return 1;
    }
    if (v[VR_current_observer] == 1.0 && v[VR_model_mass] == 0.0) {
        snprintf(message, size, "parameter model_mass = 0.0: the current observer "
                 "(current_observer = 1) needs the vehicle's inertia, > 0; a vehicle without "
                 "inertia runs with current_observer = 0");
        return 1;
    }
    if (v[VR_dt_internal] / v[VR_acceleration_filter] >= EULER_STABILITY_LIMIT) {
        fmu_format_real(v[VR_acceleration_filter], value);
        snprintf(message, size, "parameter acceleration_filter = %s: dt_internal / "
                 "acceleration_filter must be < 2.0 (explicit Euler stability; dt_internal = "
                 "%s)", value, dt);
        return 1;
    }
    for (k = 0; k < 3; ++k) {
        const char *name = FMU_VARIABLES[RATES[k]].name;
        if (FACTORS[k] * v[RATES[k]] * v[VR_dt_internal] >= EULER_STABILITY_LIMIT) {
            fmu_format_real(v[RATES[k]], value);
            snprintf(message, size, "parameter %s = %s: %s * dt_internal must be < 2.0 "
                     "(explicit Euler stability; dt_internal = %s)", name, value, LABELS[k],
                     dt);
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
    s.current_observer = (int)v[VR_current_observer];
    s.model_mass = v[VR_model_mass];
    s.model_drag_linear = v[VR_model_drag_linear];
    s.model_drag_quadratic = v[VR_model_drag_quadratic];
    s.observer_bandwidth = v[VR_observer_bandwidth];
    s.current_max = v[VR_current_max];
    s.k_trim = v[VR_k_trim];
    s.trim_gate = v[VR_trim_gate];
    s.r_d_max = v[VR_r_d_max];
    s.acceleration_filter = v[VR_acceleration_filter];
    return s;
}

/* ------------------------------------------------------------------------------------------
 * The model (GuidanceModel)
 * ---------------------------------------------------------------------------------------- */

/* _velocity_over_ground: R(psi) (u, v), the velocity over ground in the earth frame [m/s]. */
static void velocity_over_ground(const HeldInputs *held, double *north, double *east)
{
    double cos_psi = cos(held->psi), sin_psi = sin(held->psi);
    *north = held->u * cos_psi - held->v * sin_psi;
    *east = held->u * sin_psi + held->v * cos_psi;
}

/* GuidanceModel._evaluate_colos: the course command, the heading, the path-point speed over
 * ground and the rates of the trim and the observer; e holds the path point and errors. */
static void evaluate_colos(const Settings *s, const PathPoint *point, const HeldInputs *held,
                           const States *x, Evaluation *e)
{
    double north, east, along, normal, speed, psi_d, acceleration = 0.0;
    double cos_alpha = cos(e->alpha), sin_alpha = sin(e->alpha);
    double speed_norm = fmu_hypot(point->dx_k, point->dy_k);
    CourseCommand command;
    velocity_over_ground(held, &north, &east);
    along = north * cos_alpha + east * sin_alpha;
    normal = -north * sin_alpha + east * cos_alpha;
    speed = along + s->kappa * e->x_e;
    e->u_p = speed > 0.0 ? speed : 0.0;
    e->w_dot = e->u_p / speed_norm;
    e->alpha_dot = e->w_dot * point->dalpha_dw;
    e->rate_y_trim = trim_rate(e->y_e, s->k_trim, s->trim_gate);
    command = course_command(e->alpha, point->dalpha_dw / speed_norm, along, e->y_e,
                             normal - e->alpha_dot * e->x_e, x->y_trim, e->rate_y_trim,
                             s->Delta);
    psi_d = heading_for_course(&command, held->U >= s->U_ref ? held->U : s->U_ref,
                               x->current_north, x->current_east, x->along_acceleration, s);
    if (s->current_observer) {  /* the surge force is connected: C5 and C6a */
        observer_rates(s, held, x, north, east, e);
        acceleration = along_track_acceleration(s, held, x, north, east, command.chi_d);
    }
    e->rate_along_acceleration = (acceleration - x->along_acceleration)
                                 / s->acceleration_filter;
    e->los_angle = psi_d - e->alpha;
    e->beta_used = wrap_to_pi(command.chi_d - psi_d);   /* the crab, with the turning lead */
}

/* GuidanceModel._evaluate: the path point, the errors, the law. */
static Evaluation evaluate(const Settings *s, const Path *path, const HeldInputs *held,
                           const States *x)
{
    Evaluation e;
    PathPoint point = path_evaluate(path, x->w);
    double dx, dy, cos_alpha, sin_alpha, heading_angle;
    double Delta = s->Delta, U = held->U;
    memset(&e, 0, sizeof e);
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
    if (s->law == COLOS) {
        evaluate_colos(s, &point, held, x, &e);
        return e;
    }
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
    held.u = v[VR_u];
    held.v = v[VR_v];
    held.tau_X = v[VR_tau_X];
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
    x.observer_north = v[VR_observer_north];
    x.observer_east = v[VR_observer_east];
    x.current_north = v[VR_current_north_state];
    x.current_east = v[VR_current_east_state];
    x.y_trim = v[VR_y_trim];
    x.along_acceleration = v[VR_along_acceleration];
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
    v[VR_observer_north] = x->observer_north;
    v[VR_observer_east] = x->observer_east;
    v[VR_current_north_state] = x->current_north;
    v[VR_current_east_state] = x->current_east;
    v[VR_y_trim] = x->y_trim;
    v[VR_along_acceleration] = x->along_acceleration;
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
    v[VR_current_north] = x->current_north;
    v[VR_current_east] = x->current_east;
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
        if (s->law == COLOS) {  /* _integrate_colos */
            double current_north = x->current_north + dt * now.rate_current_north;
            double current_east = x->current_east + dt * now.rate_current_east;
            bound_current(&current_north, &current_east, s->current_max);
            x->observer_north = x->observer_north + dt * now.rate_observer_north;
            x->observer_east = x->observer_east + dt * now.rate_observer_east;
            x->current_north = current_north;
            x->current_east = current_east;
            x->y_trim = x->y_trim + dt * now.rate_y_trim;
            x->along_acceleration = x->along_acceleration + dt * now.rate_along_acceleration;
        } else if (s->law == ALOS) {
            shifted = y_e + s->Delta * x->beta_alos;
            x->beta_alos += dt * (s->l_alos * held->U * s->Delta * y_e
                                  / sqrt(s->Delta * s->Delta + shifted * shifted));
        } else if (s->law == ILOS) {
            shifted = y_e + s->sigma_ilos * x->y_int;
            x->y_int += dt * (s->Delta * y_e / (s->Delta * s->Delta + shifted * shifted));
        } else if (s->law == ELOS || s->law == IELOS) {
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
    velocity_over_ground(&held, &x.observer_north, &x.observer_east);
    e = evaluate(&s, path, &held, &x);  /* with zero states: y_e does not depend on them */
    x.p_eso = -s.k_eso * e.y_e;
    x.los_angle_prev = 0.0;
    e = evaluate(&s, path, &held, &x);
    x.los_angle_prev = e.los_angle;
    store_states(v, &x);
    update_outputs(v, &s, &e, &x);
    v[VR_psi_d_prev] = v[VR_psi_d];
    v[VR_r_d] = 0.0;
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
    if (s.law == COLOS && h > 0.0) {
        v[VR_r_d] = rate_feedforward(v[VR_psi_d], v[VR_psi_d_prev], h, s.r_d_max);
        v[VR_psi_d_prev] = v[VR_psi_d];
    }
    return 0;
}
