/* One communication step of cosim.master's coupled loop, compiled: the FMI calls of the
   step in their order (the plan cosim.master._CompiledSteps builds from the same call
   sequence as the Python loop), with the values moved between the calls and the record
   line without Python in between. It computes nothing but t_k = k h (as Python's k * h)
   and the end test, so the results are those of the Python loop bit for bit
   (tests/test_master.py compares the FMI run with the in-process one).

   Called through ctypes.PyDLL (the GIL held): the FMUs' binaries take the GIL at each call
   that runs Python, and their log messages reach the master's Python logger. */
#include <stddef.h>

/* fmi2GetReal and fmi2SetReal (the same arguments; a set reads value[] only) */
typedef int (*RealCall)(void *component, const unsigned *refs, size_t count, double *value);
typedef int (*StepCall)(void *component, double t, double h, int no_prior_state);

enum { GET = 0, SET = 1, STEP = 2, MAX_VALUES = 256 };

/* One FMI call; ``at``: the record line's indices of the values got (GET) or set (SET). */
typedef struct {
    long kind;
    void *function;
    void *component;
    const unsigned *refs;
    long count;
    const long *at;
} Call;

/* calls[0, before) run before the end test, calls[before, total) after it. */
typedef struct {
    const Call *calls;
    long before, total;
    long rear_x;  /* the line's index of the rear wheel's x */
    double end;   /* the end test: rear wheel x > end, or k == n_max */
    double h;
    long n_max;
} Plan;

/* Step k into ``line``, the record line of step k (the master holds the record's
   lines a chunk at a time: cosim.master.RECORD_CHUNK). Returns -1 when the step is done, -2 when it is the run's
   last (its line holds the values got before the end test; the calls after it are not
   made), or the index of the call that returned a status worse than fmi2Warning (the
   status in *status; the values of a get that failed are not written). */
long master_step(const Plan *p, double *line, long k, int *status)
{
    double t = (double)k * p->h;
    double values[MAX_VALUES];
    for (long i = 0; i < p->total; i++) {
        if (i == p->before && (line[p->rear_x] > p->end || k == p->n_max))
            return -2;
        const Call *c = p->calls + i;
        int s;
        if (c->kind == STEP) {
            s = ((StepCall)c->function)(c->component, t, p->h, 1);
        } else if (c->kind == SET) {
            for (long j = 0; j < c->count; j++)
                values[j] = line[c->at[j]];
            s = ((RealCall)c->function)(c->component, c->refs, (size_t)c->count, values);
        } else {
            s = ((RealCall)c->function)(c->component, c->refs, (size_t)c->count, values);
            if (s <= 1)
                for (long j = 0; j < c->count; j++)
                    line[c->at[j]] = values[j];
        }
        if (s > 1) {
            *status = s;
            return i;
        }
    }
    return -1;
}
