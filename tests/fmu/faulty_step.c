/*
 * Test-only fault injection for the early-return rule and the event rule (docs/spec.md §7),
 * built by tests/faulty_fmu.py and never part of the product FMU. The plant is the installed
 * FMI 3.0 FMU's own shipped sources (sources/ of FrictionOscillator-fmi3.fmu) compiled as they
 * are; only their fmi3DoStep, fmi3UpdateDiscreteStates, fmi3EnterEventMode, fmi3EnterStepMode and
 * fmi3EnterInitializationMode are renamed to unstick_plant_<name> (objcopy) and wrapped here.
 * From the communication point FAULT_FROM on, the wrapper of fmi3DoStep reports an FMI 3.0 early
 * return whose lastSuccessfulTime a trusting master would take as the new time:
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
 * and, in an Event Mode at a time >= FAULT_FROM (the time the last doStep reached), or from a
 * doStep from FAULT_FROM on, an output of the event rule:
 *
 *   FAULT_KIND 8  fmi3UpdateDiscreteStates: discreteStatesNeedUpdate true at every call
 *              9  fmi3UpdateDiscreteStates: discreteStatesNeedUpdate true at the first
 *                 FAULT_SETTLE - 1 calls of each Event Mode, then false (it settles at the
 *                 FAULT_SETTLE-th; accepted); fmi3EnterStepMode before that is fmi3Error
 *             10  fmi3DoStep: the plant's step, then terminateSimulation true
 *             11  fmi3UpdateDiscreteStates: terminateSimulation true
 *             12  fmi3UpdateDiscreteStates: nextEventTimeDefined true, nextEventTime = t + 1
 *             13  fmi3DoStep: a full return of the plant's step with eventHandlingNeeded (an
 *                 event at its end; accepted); the next fmi3DoStep without fmi3EnterEventMode
 *                 between is fmi3Error
 *
 * Every other fmi3 function is the plant's own.
 */
#include <math.h>

#include "fmi3Functions.h"

#ifndef FAULT_SETTLE
#define FAULT_SETTLE 10
#endif

#if !defined(FAULT_KIND) || !defined(FAULT_FROM)
#error "FAULT_KIND and FAULT_FROM are compile definitions of the test build (tests/faulty_fmu.py)"
#endif

/* the plant's own functions, renamed in its object file */
fmi3DoStepTYPE unstick_plant_fmi3DoStep;
fmi3UpdateDiscreteStatesTYPE unstick_plant_fmi3UpdateDiscreteStates;
fmi3EnterEventModeTYPE unstick_plant_fmi3EnterEventMode;
fmi3EnterStepModeTYPE unstick_plant_fmi3EnterStepMode;
fmi3EnterInitializationModeTYPE unstick_plant_fmi3EnterInitializationMode;

/* the time the last doStep reached (the time of an Event Mode), from the initialization on */
static double g_now = 0.0;
/* FAULT_KIND 9: calls of fmi3UpdateDiscreteStates left in this Event Mode before it settles */
static int g_unsettled = 0;
/* FAULT_KIND 13: eventHandlingNeeded returned, fmi3EnterEventMode not called since */
static int g_event_pending = 0;

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    g_now = startTime;
    g_unsettled = (FAULT_KIND == 9 && startTime >= FAULT_FROM) ? FAULT_SETTLE - 1 : 0;
    g_event_pending = 0;
    return unstick_plant_fmi3EnterInitializationMode(instance, toleranceDefined, tolerance,
                                                     startTime, stopTimeDefined, stopTime);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    g_event_pending = 0;
    g_unsettled = (FAULT_KIND == 9 && g_now >= FAULT_FROM) ? FAULT_SETTLE - 1 : 0;
    return unstick_plant_fmi3EnterEventMode(instance);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    if (g_unsettled > 0)
        return fmi3Error; /* the event iteration has not settled */
    return unstick_plant_fmi3EnterStepMode(instance);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    const fmi3Status status = unstick_plant_fmi3UpdateDiscreteStates(
        instance, discreteStatesNeedUpdate, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined,
        nextEventTime);
    if (status > fmi3Warning || g_now < FAULT_FROM)
        return status;
    switch (FAULT_KIND) {
    case 8: *discreteStatesNeedUpdate = fmi3True; break;
    case 9:
        if (g_unsettled > 0) {
            g_unsettled -= 1;
            *discreteStatesNeedUpdate = fmi3True;
        }
        break;
    case 11: *terminateSimulation = fmi3True; break;
    case 12:
        *nextEventTimeDefined = fmi3True;
        *nextEventTime = g_now + 1.0;
        break;
    default: break;
    }
    return status;
}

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
    if (g_event_pending)
        return fmi3Error; /* FAULT_KIND 13: the event at the last step's end was not handled */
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
    if (status <= fmi3Warning)
        g_now = *earlyReturn ? *lastSuccessfulTime : t + h;
    if (faulty && status <= fmi3Warning && FAULT_KIND == 10)
        *terminateSimulation = fmi3True;
    if (faulty && status <= fmi3Warning && FAULT_KIND == 13 && !*earlyReturn) {
        *eventHandlingNeeded = fmi3True;
        g_event_pending = 1;
    }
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
