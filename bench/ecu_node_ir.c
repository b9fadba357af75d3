/*
 * Driver for the callgrind instruction count of the ECU node per lock-step step: one SimTime and
 * one PlantState frame (E2E verify + freshness + counter check + unpack, controller step,
 * ImpulseCmd pack + E2E protect).
 *   ecu_node_ir N    -- feeds N steps (alternating moving / stuck samples)
 * Run by bench/bench_ecu_node_ir.py under valgrind --tool=callgrind (float core, as on every
 * ECU host).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "unstick/ecu_node.h"

int main(int argc, char **argv)
{
    const long n = argc > 1 ? strtol(argv[1], NULL, 10) : 1000;
    unstick_params_t p;
    (void)unstick_params_default(&p);
    static unstick_ecu_node_t node;
    if (unstick_ecu_node_init(&node, &p) != 0) {
        return 1;
    }
    unstick_e2e_tx_t tx_time, tx_state;
    (void)unstick_e2e_tx_init(&tx_time);
    (void)unstick_e2e_tx_init(&tx_state);
    unstick_can_frame_t out[UNSTICK_ECU_MAX_OUT];
    long answers = 0;
    for (long i = 0; i < n; ++i) {
        struct unstick_can_sim_time_t st;
        (void)unstick_can_sim_time_init(&st);
        st.time_us = 1000u * (uint64_t)i;
        unstick_can_frame_t t = {.id = UNSTICK_CAN_SIM_TIME_FRAME_ID, .len = 8};
        (void)unstick_can_sim_time_pack(t.data, &st, 8);
        (void)unstick_e2e_protect_next(&tx_time, UNSTICK_CAN_SIM_TIME_FRAME_ID, t.data, NULL, 0u);
        (void)unstick_ecu_node_rx(&node, &t, 0u, out);

        struct unstick_can_plant_state_t ps;
        (void)unstick_can_plant_state_init(&ps);
        ps.position = (i % 2) ? -0.5f : 0.25f;
        ps.stuck = (uint8_t)(i % 2);
        ps.seq = (uint8_t)(i % 128);
        unstick_can_frame_t in = {.id = UNSTICK_CAN_PLANT_STATE_FRAME_ID, .len = 8};
        (void)unstick_can_plant_state_pack(in.data, &ps, 8);
        uint8_t implicit[UNSTICK_E2E_TIME_IMPLICIT_LEN]; /* the SimTime just sent */
        (void)unstick_e2e_time_implicit(st.time_us, implicit);
        (void)unstick_e2e_protect_next(&tx_state, UNSTICK_CAN_PLANT_STATE_FRAME_ID, in.data,
                                       implicit, UNSTICK_E2E_TIME_IMPLICIT_LEN);
        answers += unstick_ecu_node_rx(&node, &in, 0u, out) > 0;
    }
    printf("%ld answers, %lu impulses\n", answers,
           (unsigned long)unstick_ecu_node_impulse_count(&node));
    return answers == n ? 0 : 1;
}
