/* The master's step loop in C (core/native_loop.py builds the plan and compiles this file).

   The Python master (core/master.py) spends most of a step in its own code and in ctypes'
   conversions around the nine FMI calls of a three-FMU system; this loop makes the same calls
   in the same order, with the same values, straight through the FMUs' function pointers.
   A plan is a list of operations, one per FMI call of a step (the order is the algorithm:
   Gauss-Seidel or Jacobi); the run's table of values (core/value_table.py) is shared with
   Python, and so are the ring the rows go into and the watchdog's call record (in a
   supervised run both are files mapped by the supervisor too).

   Per operation:
     SET   the inputs' columns gathered from their sources' columns, copied to the batch's own
           buffer when it is not a view of the table (converted for Integer and Boolean), then
           fmi2Set<Type> / fmi3Set<Type>;
     STEP  fmi2DoStep(t, t_next - t) / fmi3DoStep;
     GET   fmi2Get<Type> / fmi3Get<Type>, the values checked for finiteness (Real), copied to
           the table when the buffer is not a view of it.
   Each call is told to the call record as CallRecord.begin and end do (core/process/supervisor.py):
   the call's number and time, then the count made odd; the count made even after it.

   The loop stops at the first call that returns above Warning or the first output that is
   not finite, and says which operation and value; Python then raises the same error the
   Python loop raises. It also returns after the steps it was given (or when a ring of its
   own process is full), so that Python takes rows, reports progress and sees signals. */
#define _POSIX_C_SOURCE 199309L   /* clock_gettime, nanosleep */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

enum { OP_SET = 0, OP_STEP = 1, OP_GET = 2 };
enum { VALUE_F64 = 0, VALUE_I32 = 1, VALUE_BOOL8 = 2 };   /* C types of a batch's buffer */
enum { STOP_NONE = 0, STOP_REFUSED = 1, STOP_NOT_FINITE = 2, STOP_ASKED = 3 };

typedef int (*Fmi2Values)(void *, const uint32_t *, size_t, void *);
typedef int (*Fmi3Values)(void *, const uint32_t *, size_t, void *, size_t);
typedef int (*Fmi2DoStep)(void *, double, double, int);
typedef int (*Fmi3DoStep)(void *, double, double, uint8_t, uint8_t *, uint8_t *, uint8_t *,
                          double *);

typedef struct {
    int32_t kind;             /* OP_SET, OP_STEP, OP_GET */
    int32_t fmi3;             /* 1: the FMI 3.0 signature */
    int32_t value_type;       /* VALUE_F64, VALUE_I32, VALUE_BOOL8 */
    int32_t is_view;          /* 1: the buffer is the table's run of `columns` */
    int32_t at_next;          /* 1: the call is told at t_next, not t (the Python loop's) */
    int32_t padding;
    int64_t call_id;          /* the call's number in the call record */
    int64_t component;        /* index of the component (its timer) */
    int64_t count;            /* values in the batch */
    void *function;           /* the FMU's FMI function */
    void *instance;           /* its fmi2Component / fmi3Instance */
    const uint32_t *refs;     /* value references */
    void *buffer;             /* the batch's values, of value_type */
    const int64_t *columns;   /* the table's column of each value */
    const int64_t *sources;   /* SET: the table's column of each value's source */
} Operation;

typedef struct {
    const Operation *operations;
    int64_t operation_count;
    double *table;            /* the run's values */
    int64_t width;            /* columns of the table */
    double start_time, step_size, stop_time;
    int64_t total_steps;
    int64_t stride;           /* a row every `stride` steps, and after the last */
    volatile uint64_t *ring_counts;   /* the ring of rows: rows written, rows read */
    double *ring_rows;        /* its rows: the time, then the recorded columns */
    int64_t ring_capacity;    /* rows it holds */
    int64_t row_width;        /* numbers in a row */
    const int64_t *row_columns;   /* the table's column of each recorded value */
    int64_t wait_for_room;    /* 1: a full ring waits for its reader; 0: the loop returns */
    volatile uint64_t *record_count;   /* the call record's header, or NULL */
    volatile int64_t *record_call;
    volatile double *record_time;
    double *spent_s;          /* per component: seconds inside its FMI calls, or NULL */
    /* filled in by run_steps */
    int32_t stop;             /* STOP_NONE, STOP_REFUSED, STOP_NOT_FINITE, STOP_ASKED */
    int32_t status;           /* STOP_REFUSED: the status returned */
    int64_t stop_operation;   /* the operation that stopped the run */
    int64_t stop_value;       /* STOP_NOT_FINITE: the value's index in its batch */
    double stop_time_s;       /* the time the stopping call was made at */
} Loop;

/* t_k = t0 + k h; the last point is the stop time itself (master.Settings.time). */
static double grid_time(const Loop *loop, int64_t k)
{
    if (k >= loop->total_steps) return loop->stop_time;
    return loop->start_time + (double)k * loop->step_size;
}

static double now_s(void)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

static void begin_call(const Loop *loop, int64_t call_id, double time_s)
{
    if (loop->record_count == NULL) return;
    uint64_t count = *loop->record_count;
    *loop->record_call = call_id;
    *loop->record_time = time_s;
    count += 1 + (count & 1);           /* the next odd count: a call under way */
    __atomic_store_n(loop->record_count, count, __ATOMIC_RELEASE);
}

static void end_call(const Loop *loop)
{
    if (loop->record_count == NULL) return;
    uint64_t count = *loop->record_count;
    __atomic_store_n(loop->record_count, count + (count & 1), __ATOMIC_RELEASE);
}

/* The inputs' columns from their sources', then the batch's own buffer from the table. */
static void gather(const Loop *loop, const Operation *op)
{
    double *table = loop->table;
    for (int64_t i = 0; i < op->count; i++) table[op->columns[i]] = table[op->sources[i]];
    if (op->is_view) return;
    for (int64_t i = 0; i < op->count; i++) {
        double value = table[op->columns[i]];
        if (op->value_type == VALUE_F64) ((double *)op->buffer)[i] = value;
        else if (op->value_type == VALUE_I32) ((int32_t *)op->buffer)[i] = (int32_t)value;
        else ((uint8_t *)op->buffer)[i] = value != 0.0;
    }
}

/* The batch's values into the table; the index of the first Real that is not finite, or -1. */
static int64_t store(const Loop *loop, const Operation *op)
{
    double *table = loop->table;
    int64_t bad = -1;
    for (int64_t i = 0; i < op->count; i++) {
        double value;
        if (op->value_type == VALUE_F64) value = ((double *)op->buffer)[i];
        else if (op->value_type == VALUE_I32) value = (double)((int32_t *)op->buffer)[i];
        else value = ((uint8_t *)op->buffer)[i] ? 1.0 : 0.0;
        if (op->value_type == VALUE_F64 && bad < 0 && !isfinite(value)) bad = i;
        if (!op->is_view) table[op->columns[i]] = value;
    }
    return bad;
}

/* The FMI call of an operation; its status. An fmi3DoStep's terminateSimulation sets
   `*stop_at` to the time the FMU asks the run to end at (its lastSuccessfulTime if it returned
   early), which is otherwise left as it is. */
static int call(const Operation *op, double t, double t_next, double *stop_at)
{
    if (op->kind == OP_STEP) {
        if (op->fmi3) {
            uint8_t event = 0, terminate = 0, early = 0;
            double last = t_next;
            int status = ((Fmi3DoStep)op->function)(op->instance, t, t_next - t, 1, &event,
                                                    &terminate, &early, &last);
            if (terminate) *stop_at = (early && last < t_next) ? last : t_next;
            return status;
        }
        return ((Fmi2DoStep)op->function)(op->instance, t, t_next - t, 1);
    }
    if (op->fmi3)
        return ((Fmi3Values)op->function)(op->instance, op->refs, (size_t)op->count,
                                          op->buffer, (size_t)op->count);
    return ((Fmi2Values)op->function)(op->instance, op->refs, (size_t)op->count, op->buffer);
}

/* One operation at step t -> t_next; 0, or the stop it caused (recorded in the loop). */
static int operate(Loop *loop, int64_t index, double t, double t_next)
{
    const Operation *op = &loop->operations[index];
    double time_s = op->at_next ? t_next : t;
    if (op->kind == OP_SET) gather(loop, op);
    double started = loop->spent_s ? now_s() : 0.0;
    begin_call(loop, op->call_id, time_s);
    double stop_at = NAN;
    int status = call(op, t, t_next, &stop_at);
    end_call(loop);
    if (loop->spent_s) loop->spent_s[op->component] += now_s() - started;
    loop->stop_operation = index;
    loop->stop_time_s = time_s;
    loop->status = status;
    if (!isnan(stop_at) && status <= 2) {   /* the FMU asks to end the run (FMI 3.0), */
        loop->stop_time_s = stop_at;        /* with Discard too: Python judges its log */
        return loop->stop = STOP_ASKED;
    }
    if (status > 1)                     /* above Warning (FMI 2.0 and 3.0) */
        return loop->stop = STOP_REFUSED;
    if (op->kind == OP_GET) {
        int64_t bad = store(loop, op);
        if (bad >= 0) {
            loop->stop_value = bad;
            return loop->stop = STOP_NOT_FINITE;
        }
    }
    return STOP_NONE;
}

static uint64_t room(const Loop *loop)
{
    uint64_t written = loop->ring_counts[0];
    uint64_t read = __atomic_load_n(&loop->ring_counts[1], __ATOMIC_ACQUIRE);
    return (uint64_t)loop->ring_capacity - (written - read);
}

/* A row into the ring, published (the count of rows written advanced) once it is whole, as
   supervisor.RowRing.put does: a row in a shared ring survives a crash of this process. */
static void record_row(Loop *loop, double time_s)
{
    struct timespec pause = {0, 1000000};   /* 1 ms: the reader takes rows every 20 ms */
    while (room(loop) == 0) nanosleep(&pause, NULL);
    uint64_t written = loop->ring_counts[0];
    double *row = loop->ring_rows + (written % (uint64_t)loop->ring_capacity) * loop->row_width;
    row[0] = time_s;
    for (int64_t i = 1; i < loop->row_width; i++) row[i] = loop->table[loop->row_columns[i - 1]];
    __atomic_store_n(&loop->ring_counts[0], written + 1, __ATOMIC_RELEASE);
}

/* Steps first_step+1 .. at most last_step (counted from the start: step k ends at t_k); stops
   early when an operation stops the run, or when the ring is full and is not to be waited
   for (a ring of this process's, taken by Python when the loop returns). The steps done. */
int64_t run_steps(Loop *loop, int64_t first_step, int64_t last_step)
{
    loop->stop = STOP_NONE;
    int64_t k = first_step;
    while (k < last_step && (loop->wait_for_room || room(loop) > 0)) {
        double t = grid_time(loop, k), t_next = grid_time(loop, k + 1);
        for (int64_t i = 0; i < loop->operation_count; i++)
            if (operate(loop, i, t, t_next) != STOP_NONE) return k - first_step;
        k++;
        if (k % loop->stride == 0 || k == loop->total_steps) record_row(loop, t_next);
    }
    return k - first_step;
}

/* What an FMI function of the benchmark's "master alone" does: nothing, and says OK. */
int no_op_values(void *instance, const uint32_t *refs, size_t count, void *values)
{
    (void)instance; (void)refs; (void)count; (void)values;
    return 0;
}

int no_op_step(void *instance, double t, double h, int no_prior_state)
{
    (void)instance; (void)t; (void)h; (void)no_prior_state;
    return 0;
}
