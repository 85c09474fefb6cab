/*
 * simulate_walk.c: ten steps of walkcycle's built-in periodic walk through the C ABI.
 *
 * Prints every event (knee lock, heel strike, toe-off) with its energy before and
 * after, then the energy books of each step (toe-off to toe-off), then the final state.
 *
 *   cc -std=c99 -Wall -Wextra -pedantic -I../include simulate_walk.c \
 *      -L../target/release -lwalkcycle -Wl,-rpath,../target/release -o simulate_walk
 */
#include <stdio.h>
#include <stdlib.h>

#include "walkcycle.h"

/* Significant digits of the printed numbers: 6 by default; the environment variable
 * WC_DIGITS asks for more (17 round-trips a double: the tests compare with the Rust
 * API that way). */
static int digits(void)
{
    const char *s = getenv("WC_DIGITS");
    int d = s != NULL ? atoi(s) : 0;
    return d >= 1 && d <= 17 ? d : 6;
}

#define STEPS 10

static const char *const EVENT_NAMES[] = {"knee_lock", "heel_strike", "toe_off"};

static int fail(const char *what)
{
    fprintf(stderr, "%s failed: %s\n", what, wc_last_error_message());
    return 1;
}

int main(void)
{
    const int D = digits();
    WcModel *model = wc_model_new();
    WcState state;
    WcEvent event;
    WcStepRecord step;
    size_t printed = 0;
    size_t i;
    int status = 0;

    if (model == NULL) {
        return fail("wc_model_new");
    }
    printf("walkcycle %s: %d steps of the built-in walk\n", wc_version(), STEPS);

    /* Advance in 10 ms slices until the tenth toe-off; the trajectory does not
     * depend on the slicing. */
    while (wc_model_step_record_count(model) < STEPS) {
        size_t n;
        if (wc_model_advance(model, 0.01) != WC_OK) {
            status = fail("wc_model_advance");
            break;
        }
        n = wc_model_event_count(model);
        for (; printed < n; printed++) {
            if (wc_model_get_event(model, printed, &event) != WC_OK) {
                status = fail("wc_model_get_event");
                break;
            }
            printf("event %zu %s step=%d t=%.*g E_before=%.*g E_after=%.*g\n", printed,
                   EVENT_NAMES[event.kind], event.step, D, event.t, D, event.energy_before,
                   D, event.energy_after);
        }
    }

    for (i = 0; i < wc_model_step_record_count(model); i++) {
        if (wc_model_get_step_record(model, i, &step) != WC_OK) {
            status = fail("wc_model_get_step_record");
            break;
        }
        printf("step %d t_start=%.*g duration=%.*g length=%.*g energy_lost=%.*g "
               "knee_lock_loss=%.*g heel_strike_loss=%.*g viscous_loss=%.*g "
               "muscle_work=%.*g cost_of_transport=%.*g\n",
               step.index, D, step.t_start, D, step.duration, D, step.step_length, D, step.energy_lost,
               D, step.knee_lock_loss, D, step.heel_strike_loss, D, step.viscous_loss, D, step.muscle_work,
               D, step.cost_of_transport);
    }

    if (wc_model_get_state(model, &state) != WC_OK) {
        status = fail("wc_model_get_state");
    } else {
        printf("final t=%.*g phase=%d heel_strikes=%d energy=%.*g energy_lost=%.*g\n", D, state.t,
               state.phase, state.step_count, D, state.energy, D, state.energy_lost);
    }
    wc_model_free(model);
    return status;
}
