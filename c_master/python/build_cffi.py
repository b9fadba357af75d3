"""Emit the C source of the cffi binding of the C co-simulation master (out-of-line API mode).

Usage: python build_cffi.py OUT.c

Run by c_master/CMakeLists.txt at package build time; CMake compiles OUT.c with the master
(cmaster.c, fmu_plant.c) and the double controller core into ``unstick._cmaster``. The core's
declarations are the ones written once in ``c_controller/python/cffi_core.py`` (the master runs
the double core, as the ``sil`` transport does); the master's own mirror
``c_master/include/unstick/cmaster.h``, whose ``unstick_master_t`` stays opaque here (cffi takes
its size from the compiler). In API mode the C compiler checks every declaration against the real
headers and takes every ``...`` constant from them, so a drift is a build error.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "c_controller" / "python"))
import cffi_core

_ERRORS = ("OK", "ERR_NULL", "ERR_ARG", "ERR_LIBRARY", "ERR_INSTANTIATE", "ERR_FMU", "ERR_TIME")
_ERRORS += ("ERR_CLOSED", "ERR_EARLY_RETURN", "ZERO_PROGRESS_LIMIT", "ERR_EVENT")
_ERRORS += ("EVENT_ITERATION_LIMIT",)

MASTER = """
typedef enum { UNSTICK_MASTER_SAMPLED = 0, UNSTICK_MASTER_EVENTS = 1 } unstick_master_loop_t;

typedef struct {
    uint32_t x;
    uint32_t v;
    uint32_t stuck;
    uint32_t stick_events;
    uint32_t impulse;
    uint32_t impulse_seq;
    uint32_t u;
    uint32_t w;
} unstick_master_vrs_t;

typedef struct {
    int fmi_version;
    int loop;
    const char *library;
    const char *token;
    const char *resources;
    const char *instance_name;
    unstick_master_vrs_t vrs;
} unstick_master_spec_t;

typedef struct { ...; } unstick_master_t;

typedef struct {
    size_t n_runs;
    size_t n_params;
    const uint32_t *param_vrs;
    const double *params;
    const double *u;
    const double *w;
    size_t n_controller;
    const int32_t *controller_ids;
    const double *controller;
    const double *max_impulse;
    const double *step;
    const int64_t *n_steps;
    const double *setpoint;
    const double *band;
} unstick_master_runs_t;

typedef struct {
    double final_x;
    double final_v;
    double final_error;
    double time_to_band;
    double max_ratio;
    int64_t impulses;
    int64_t refused;
    int64_t missed;
    int64_t stick_events;
    int64_t stuck_positions;
    int64_t do_steps;
    int64_t event_points;
    int32_t status;
    int32_t converged;
} unstick_master_row_t;

typedef struct {
    size_t capacity;
    double *impulse_times;
    double *impulse_values;
    double *stuck_positions;
} unstick_master_trace_t;

int unstick_master_open(unstick_master_t *master, const unstick_master_spec_t *spec);
long unstick_master_run(unstick_master_t *master, const unstick_master_runs_t *runs,
                        unstick_master_row_t *rows, const unstick_master_trace_t *trace);
const char *unstick_master_message(const unstick_master_t *master);
void unstick_master_close(unstick_master_t *master);

/* binding only: 1 when built with UNSTICK_SANITIZE (ASan + UBSan) */
int unstick_binding_sanitized(void);
"""

SOURCE = """
#include "unstick/cmaster.h"
#include "unstick/controller.h"
#if UNSTICK_REAL_IS_FLOAT
#error "the C master runs the double core, as the sil transport does"
#endif
#ifndef UNSTICK_SANITIZED
#define UNSTICK_SANITIZED 0
#endif
static int unstick_binding_sanitized(void) { return UNSTICK_SANITIZED; }
"""


def cdef() -> str:
    """The core's declarations (double) and the master's."""
    errors = cffi_core.defines(f"UNSTICK_MASTER_{e}" for e in _ERRORS)
    sizes = cffi_core.defines(["UNSTICK_MASTER_MESSAGE_MAX", "UNSTICK_MASTER_STRING_MAX"])
    return cffi_core.core("double") + errors + sizes + MASTER


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: build_cffi.py OUT.c", file=sys.stderr)
        return 2
    cffi_core.emit("unstick._cmaster", cdef(), SOURCE, argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
