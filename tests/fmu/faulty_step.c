/*
 * Test-only fault injection for the early-return rule (docs/spec.md §7), built by
 * tests/faulty_fmu.py and never part of the product FMU. The plant is the installed FMI 3.0
 * FMU's own shipped sources (sources/ of FrictionOscillator-fmi3.fmu) compiled as they are; only
 * their fmi3DoStep is renamed to unstick_plant_fmi3DoStep (objcopy) and wrapped here. From the
 * communication point FAULT_FROM on, the wrapper reports an FMI 3.0 early return whose
 * lastSuccessfulTime a trusting master would take as the new time:
 *
 *   FAULT_KIND 1  early return at t itself, no eventHandlingNeeded; the plant does not step
 *              2  early return at t itself with eventHandlingNeeded, at every call (a spin)
 *              3  the plant's step, then an early return at t + 2h (beyond the requested step)
 *              4  the plant's step, then an early return at NaN
 *              5  the plant's step, then an early return at t - h (backwards)
 *              6  the plant's step, then an early return at +inf
 *              7  an early return at t with eventHandlingNeeded once per communication point,
 *                 then the plant's own step from it (a rule-abiding event at t; accepted)
 *
 * Every other fmi3 function is the plant's own.
 */
#include <math.h>

#include "fmi3Functions.h"

#if !defined(FAULT_KIND) || !defined(FAULT_FROM)
#error "FAULT_KIND and FAULT_FROM are compile definitions of the test build (tests/faulty_fmu.py)"
#endif

/* the plant's own fmi3DoStep, renamed in its object file */
fmi3DoStepTYPE unstick_plant_fmi3DoStep;

/* FAULT_KIND 7: the communication point of the last early return at t (one per point; a new
 * run's first point differs from the last run's last one) */
static double g_zero_at = -1.0;

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    const double t = currentCommunicationPoint, h = communicationStepSize;
    const int faulty = (t >= FAULT_FROM);
    const int at_start = FAULT_KIND == 1 || FAULT_KIND == 2 || (FAULT_KIND == 7 && t != g_zero_at);
    fmi3Status status;
    if (faulty && at_start && eventHandlingNeeded != NULL && terminateSimulation != NULL &&
        earlyReturn != NULL && lastSuccessfulTime != NULL) {
        g_zero_at = t;
        *eventHandlingNeeded = (FAULT_KIND == 1) ? fmi3False : fmi3True;
        *terminateSimulation = fmi3False;
        *earlyReturn = fmi3True;
        *lastSuccessfulTime = t;
        return fmi3OK;
    }
    status = unstick_plant_fmi3DoStep(instance, t, h, noSetFMUStatePriorToCurrentPoint,
                                      eventHandlingNeeded, terminateSimulation, earlyReturn,
                                      lastSuccessfulTime);
    if (!faulty || status > fmi3Warning || FAULT_KIND < 3 || FAULT_KIND > 6)
        return status;
    *earlyReturn = fmi3True;
    switch (FAULT_KIND) {
    case 3: *lastSuccessfulTime = t + 2.0 * h; break;
    case 4: *lastSuccessfulTime = NAN; break;
    case 5: *lastSuccessfulTime = t - h; break;
    default: *lastSuccessfulTime = INFINITY; break;
    }
    return status;
}
