"""Robots in SIMD lanes: a block of LANES robots advanced together, one step at a time.

The paper's loop (dynamic plant, RK4, the cascade-synergetic controller with analytic
v_c', omega_c' and no shaping, the true state seen, no delay, the torque limit alone; torque
noise and slips as configured) for a batch, with the block's state in structure-of-arrays
layout (lane_block.py): one flat work array of rows of LANES doubles, so that the inner loop
over the block's lanes is straight-line arithmetic on contiguous rows, which LLVM packs into
ymm/zmm registers; the blocks run on numba's number of threads. The laws are the scalar
kernels the scalar loop runs (kinematic.outer_loop, kinematic_law_rates_cs,
synergetic_accelerations, models.inverse_dynamics_of, models.step_dynamic_travel_of,
metrics.accumulate_of, pcg64.pcg64_step), inlined into the lane loop; what is per robot and
branchy (a slip's recovery, a divergence, the log and, when recorded, its wheels) is done lane
by lane after it.

Transcendentals: "libm" calls math.sin/cos/hypot per lane, in the scalar loop's order, so a
robot's results are bit for bit the scalar loop's (tests/test_lanes.py); "poly" uses
poly_trig's polynomials, which vectorise, and differ from libm by at most 1 ulp per call
(the difference this makes to whole runs is bounded in tests/test_lanes.py and
docs/reproducibility.md). A robot that stops (diverged) is carried along in its lane, frozen in
its metrics, until the block ends.

`covers(...)` says which batches this loop runs; every other batch runs the scalar loop.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import get_num_threads, njit

from syntrack.actuators import clip_torque
from syntrack.closed_loop import Applied, Command
from syntrack.controllers.kinematic import kinematic_law_rates_cs, outer_loop
from syntrack.controllers.layout import C_DERIVATIVE, C_SHAPE, DERIVATIVE_ANALYTIC
from syntrack.controllers.shaping import SH_ENABLED
from syntrack.controllers.synergetic import CTRL_CASCADE_SYNERGETIC, synergetic_accelerations
from syntrack.disturbances import (
    uniform_around,
)
from syntrack.divergence import CAUSE_NON_FINITE_CONTROL, CAUSE_NONE, divergence_cause
from syntrack.lane_block import (
    LANES,
    R_HI,
    R_INC_HI,
    R_INC_LO,
    R_LO,
    W_ACC,
    W_C_M_V,
    W_C_M_W,
    W_C_MCD,
    W_C_R,
    W_C_R_OVER_L,
    W_E_POS,
    W_FORCE_MEAN,
    W_HALF_TRACK,
    W_HALF_WIDTH,
    W_INV_R,
    W_K_THETA,
    W_K_X,
    W_K_Y,
    W_L_OVER_R,
    W_LIMIT,
    W_LOG,
    W_M_V,
    W_M_W,
    W_MCD,
    W_NOISE_ON,
    W_OK,
    W_OMEGA,
    W_PHI_L,
    W_PHI_R,
    W_R,
    W_RUNNING,
    W_T_OMEGA,
    W_T_V,
    W_THETA,
    W_TORQUE_MEAN,
    W_TRAVEL,
    W_V,
    W_X,
    W_Y,
    load_blocks,
    store_blocks,
)
from syntrack.metrics import N_ACC, accumulate_of
from syntrack.models import (
    INTEGRATOR_RK4,
    PLANT_DYNAMIC,
    inverse_dynamics_of,
    step_dynamic_travel_of,
    wheel_angles_after,
    wheel_speeds_of,
    wheel_torques,
)
from syntrack.pcg64 import pcg64_step, uint64_to_unit
from syntrack.poly_trig import hypot
from syntrack.results import (
    LOG_OMEGA,
    LOG_THETA,
    LOG_V,
    N_LOG,
    write_log_row,
    write_wheel_signals,
)

TRANSCENDENTALS = ("libm", "poly")


def covered_robots(plant_kind: int, ctrl_kind: int, integrator: int, cp: np.ndarray,
                   stages: np.ndarray) -> np.ndarray:
    """(N,) bool: the robots this loop could run: with the dynamic plant and RK4, the
    cascade-synergetic controller with analytic rates and no shaping, and none of the sensor,
    delay and actuator stages (stages: packed_batch.robot_stages)."""
    kinds = (plant_kind == PLANT_DYNAMIC and integrator == INTEGRATOR_RK4
             and ctrl_kind == CTRL_CASCADE_SYNERGETIC)
    return (kinds & ~stages & (cp[:, C_DERIVATIVE] == DERIVATIVE_ANALYTIC)
            & (cp[:, C_SHAPE + SH_ENABLED] == 0.0))


def covers(plant_kind: int, ctrl_kind: int, integrator: int, cp: np.ndarray,
           uses_stages: bool) -> bool:
    """Whether this loop runs a batch: every robot of it is one covered_robots allows (and
    none uses a stage: uses_stages, any of packed_batch.robot_stages)."""
    return not uses_stages and bool(covered_robots(
        plant_kind, ctrl_kind, integrator, cp, np.zeros(cp.shape[0], dtype=bool)).all())


@njit(cache=True, error_model="numpy", forceinline=True)
def _lane_period(x, y, theta, v, omega, gains, c_model, model, limit, noisy, noise, stream,
                 dt_s, ref, poly):
    """One control period and plant step of one lane, in the scalar loop's order: scalars in,
    scalars out (no array, so nothing but arithmetic in the SIMD loop). gains: (k_x, k_y,
    k_theta, T_v, T_omega); c_model, model: the controller's and the plant's model terms
    (models.model_terms, the controller's with R / l third); noise: (force mean, torque mean,
    half width); stream: the PCG64 words; ref: the reference sample (x_r .. domega_r)."""
    k_x, k_y, k_theta, t_v, t_omega = gains
    c_mcd, c_r, c_r_over_l, c_m_v, c_m_w = c_model
    mcd, r, l_over_r, m_v, m_w = model
    force_mean, torque_mean, half_width = noise
    hi, lo, inc_hi, inc_lo = stream
    x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r = ref
    # torque noise for [t_k, t_k+1): two draws from the lane's stream when enabled
    h1, l1, u1 = pcg64_step(hi, lo, inc_hi, inc_lo)
    h2, l2, u2 = pcg64_step(h1, l1, inc_hi, inc_lo)
    d1 = uniform_around(force_mean, half_width, uint64_to_unit(u1)) if noisy else 0.0
    d2 = uniform_around(torque_mean, half_width, uint64_to_unit(u2)) if noisy else 0.0
    new_hi = h2 if noisy else hi
    new_lo = l2 if noisy else lo
    # the controller (dispatch.control_step's path for this kind)
    e_x, e_y, e_theta, cos_e, sin_e, v_c, omega_c, lyap = outer_loop(
        x, y, theta, x_r, y_r, theta_r, v_r, omega_r, k_x, k_y, k_theta, poly)
    dv_c, domega_c = kinematic_law_rates_cs(e_x, e_y, cos_e, sin_e, v_r, omega_r, dv_r,
                                            domega_r, v, omega, k_x, k_y, k_theta)
    dv, domega = synergetic_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, t_v, t_omega)
    tau_v, tau_omega = inverse_dynamics_of(c_mcd, c_r, c_r_over_l, c_m_v, c_m_w, v, omega, dv,
                                           domega)
    ok = (math.isfinite(v_c) and math.isfinite(omega_c) and math.isfinite(tau_v)
          and math.isfinite(tau_omega))
    tau_r_cmd, tau_l_cmd = wheel_torques(tau_v, tau_omega)
    tau_r, sat_r = clip_torque(tau_r_cmd, limit)
    tau_l, sat_l = clip_torque(tau_l_cmd, limit)
    e_pos = hypot(x_r - x, y_r - y, poly)
    # the plant: eq. (9) by RK4, torques and noise held over the step
    nx, ny, ntheta, nv, nomega, travel = step_dynamic_travel_of(
        mcd, r, l_over_r, m_v, m_w, x, y, theta, v, omega, tau_r + tau_l, tau_r - tau_l, d1,
        d2, dt_s, INTEGRATOR_RK4, poly)
    return (nx, ny, ntheta, nv, nomega, new_hi, new_lo, ok, e_x, e_y, e_theta, v_c, omega_c,
            lyap, tau_r, tau_l, tau_r_cmd, tau_l_cmd, sat_r, sat_l, d1, d2, e_pos, travel)


@njit(cache=True, error_model="numpy", forceinline=True)
def _accumulated(keep, old, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                 saturated):
    """metrics.accumulate_of on a window's N_ACC values `old` where `keep`, else `old`."""
    new = accumulate_of(old[0], old[1], old[2], old[3], old[4], old[5], old[6], old[7], old[8],
                        old[9], old[10], t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd,
                        tau_l_cmd, saturated)
    return (new[0] if keep else old[0], new[1] if keep else old[1],
            new[2] if keep else old[2], new[3] if keep else old[3],
            new[4] if keep else old[4], new[5] if keep else old[5],
            new[6] if keep else old[6], new[7] if keep else old[7],
            new[8] if keep else old[8], new[9] if keep else old[9],
            new[10] if keep else old[10])


@njit(cache=True, error_model="numpy")
def _lanes_period(w, rw, nl, t_s, dt_s, draw, steady, step_s, ref_k, poly_flag):
    """One control period and plant step of the block's nl lanes: the SIMD loop, a function of
    its own so that nothing but it is in the loop LLVM vectorises. poly_flag: None or not,
    compile-time (see advance_block). The log rows are written whether recorded or not: a
    store a row, cheaper than a second specialisation of the loop to compile."""
    L = LANES
    poly = poly_flag is not None
    for j in range(nl):  # the SIMD loop
        x, y, theta = w[W_X * L + j], w[W_Y * L + j], w[W_THETA * L + j]
        v, omega = w[W_V * L + j], w[W_OMEGA * L + j]
        noisy = draw and w[W_NOISE_ON * L + j] != 0.0
        gains = (w[W_K_X * L + j], w[W_K_Y * L + j], w[W_K_THETA * L + j],
                 w[W_T_V * L + j], w[W_T_OMEGA * L + j])
        c_model = (w[W_C_MCD * L + j], w[W_C_R * L + j], w[W_C_R_OVER_L * L + j],
                   w[W_C_M_V * L + j], w[W_C_M_W * L + j])
        model = (w[W_MCD * L + j], w[W_R * L + j], w[W_L_OVER_R * L + j],
                 w[W_M_V * L + j], w[W_M_W * L + j])
        noise = (w[W_FORCE_MEAN * L + j], w[W_TORQUE_MEAN * L + j],
                 w[W_HALF_WIDTH * L + j])
        stream = (rw[R_HI * L + j], rw[R_LO * L + j], rw[R_INC_HI * L + j],
                  rw[R_INC_LO * L + j])
        (nx, ny, ntheta, nv, nomega, new_hi, new_lo, ok, e_x, e_y, e_theta, v_c, omega_c,
         lyap, tau_r, tau_l, tau_r_cmd, tau_l_cmd, sat_r, sat_l, d1, d2, e_pos,
         travel) = _lane_period(x, y, theta, v, omega, gains, c_model, model,
                               w[W_LIMIT * L + j], noisy, noise, stream, dt_s, ref_k, poly)
        live = ok & (w[W_RUNNING * L + j] != 0.0)
        saturated = (sat_r | sat_l) != 0
        # both windows written out: an inner loop (numba's range) would keep this one from
        # vectorising; a window is kept or not by selects, never a conditional store
        whole = W_ACC * L + j  # the whole run's N_ACC values, L apart
        old = (w[whole], w[whole + L], w[whole + 2 * L], w[whole + 3 * L], w[whole + 4 * L],
               w[whole + 5 * L], w[whole + 6 * L], w[whole + 7 * L], w[whole + 8 * L],
               w[whole + 9 * L], w[whole + 10 * L])
        (w[whole], w[whole + L], w[whole + 2 * L], w[whole + 3 * L], w[whole + 4 * L],
         w[whole + 5 * L], w[whole + 6 * L], w[whole + 7 * L], w[whole + 8 * L],
         w[whole + 9 * L], w[whole + 10 * L]) = _accumulated(
            live, old, t_s, step_s, e_pos, e_theta, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
            saturated)
        st = whole + N_ACC * L  # the steady window's, after them
        old = (w[st], w[st + L], w[st + 2 * L], w[st + 3 * L], w[st + 4 * L], w[st + 5 * L],
               w[st + 6 * L], w[st + 7 * L], w[st + 8 * L], w[st + 9 * L], w[st + 10 * L])
        (w[st], w[st + L], w[st + 2 * L], w[st + 3 * L], w[st + 4 * L], w[st + 5 * L],
         w[st + 6 * L], w[st + 7 * L], w[st + 8 * L], w[st + 9 * L],
         w[st + 10 * L]) = _accumulated(live & steady, old, t_s, step_s, e_pos, e_theta, tau_r,
                                        tau_l, tau_r_cmd, tau_l_cmd, saturated)
        # the step's log row (see the docstring; its wheels are advance_block's)
        write_log_row(w, W_LOG * L + j, L, (x, y, theta, v, omega), (x, y, theta),
                      Command(e_x, e_y, e_theta, v_c, omega_c, lyap, tau_r_cmd, tau_l_cmd),
                      Applied(tau_r, tau_l, 0.0, 0.0, sat_r, sat_l), (d1, d2), e_pos, None)
        w[W_TRAVEL * L + j] = travel
        w[W_OK * L + j] = 1.0 if ok else 0.0
        w[W_E_POS * L + j] = e_pos
        w[W_X * L + j] = nx
        w[W_Y * L + j] = ny
        w[W_THETA * L + j] = ntheta
        w[W_V * L + j] = nv
        w[W_OMEGA * L + j] = nomega
        rw[R_HI * L + j] = new_hi
        rw[R_LO * L + j] = new_lo


@njit(cache=True, error_model="numpy", inline="always")
def _log_wheels(w, j):
    """Lane j's wheels at the step just taken (the scalar loop's, bit for bit): its speeds and
    angles into the log row, the angles then advanced by the step's travel and turn (the row's
    theta before it, W_THETA's after). Lane by lane and only when recorded: nothing the
    metrics need, so the SIMD loop does none of it."""
    L = LANES
    theta_before = w[(W_LOG + LOG_THETA) * L + j]
    l_half, inv_r = w[W_HALF_TRACK * L + j], w[W_INV_R * L + j]
    phi_r, phi_l = w[W_PHI_R * L + j], w[W_PHI_L * L + j]
    speed_r, speed_l = wheel_speeds_of(w[(W_LOG + LOG_V) * L + j],
                                       w[(W_LOG + LOG_OMEGA) * L + j], l_half, inv_r)
    write_wheel_signals(w, W_LOG * L + j, L, (phi_r, phi_l, speed_r, speed_l))
    w[W_PHI_R * L + j], w[W_PHI_L * L + j] = wheel_angles_after(
        phi_r, phi_l, w[W_TRAVEL * L + j], w[W_THETA * L + j] - theta_before, l_half, inv_r)


@njit(cache=True, nogil=True, error_model="numpy")
def advance_block(i0, w, rw, n, ref, k_first, counters, slip_steps, slip_dx_m, slip_dy_m,
                  dt_s, n_steps, steady_step, recovery_threshold_m, record, log, recovery_s,
                  n_valid, cause, diverged_at_s, poly_flag):
    """Advance the block of robots i0 .. i0 + LANES - 1 over the window (the contract of
    scalar_loop.simulate_one for each of them), its work arrays w, rw (lane_block.load_blocks'
    rows of the block) in place. poly_flag: None (libm) or True (poly), a
    compile-time choice (separate specialisations); record: whether log (n, n_steps + 1,
    N_LOG) gets the steps' rows, a run-time one (so that a recorded run and a batch of
    metrics share one machine code)."""
    L = LANES
    nl = min(L, n - i0)  # the block's robots
    next_slip = counters[i0, 0]  # the same for every robot of a batch (shared slip steps)
    pending = np.full(L, -1, dtype=np.int64)
    for j in range(nl):
        pending[j] = counters[i0 + j, 1]
    n_slips = slip_steps.shape[0]
    k_last = k_first + ref.shape[0] - 1
    n_running = 0
    for j in range(nl):
        n_running += 1 if w[W_RUNNING * L + j] != 0.0 else 0
    k = k_first
    while k <= k_last and n_running > 0:
        if next_slip < n_slips and slip_steps[next_slip] == k:
            for j in range(nl):
                w[W_X * L + j] += slip_dx_m
                w[W_Y * L + j] += slip_dy_m
                pending[j] = next_slip
            next_slip += 1
        row = k - k_first
        last = k == n_steps
        steady = k >= steady_step
        step_s = 0.0 if last else dt_s
        ref_k = (ref[row, 0], ref[row, 1], ref[row, 2], ref[row, 3], ref[row, 4], ref[row, 5],
                 ref[row, 6])
        _lanes_period(w, rw, nl, k * dt_s, dt_s, not last, steady, step_s, ref_k, poly_flag)
        for j in range(nl):  # lane by lane: the outcome of the step
            if w[W_RUNNING * L + j] == 0.0:
                continue
            i = i0 + j
            if w[W_OK * L + j] == 0.0:
                n_valid[i], cause[i] = k, CAUSE_NON_FINITE_CONTROL
                diverged_at_s[i] = k * dt_s
                w[W_RUNNING * L + j] = 0.0
                n_running -= 1
                continue
            if record:
                _log_wheels(w, j)
                for s in range(N_LOG):
                    log[i, k, s] = w[(W_LOG + s) * L + j]
            p = pending[j]
            if p >= 0 and w[W_E_POS * L + j] < recovery_threshold_m:
                recovery_s[i, p] = (k - slip_steps[p]) * dt_s
                pending[j] = -1
            if last:
                n_valid[i], cause[i] = n_steps + 1, CAUSE_NONE
                w[W_RUNNING * L + j] = 0.0
                n_running -= 1
                continue
            code = divergence_cause(w[W_X * L + j], w[W_Y * L + j], w[W_THETA * L + j],
                              w[W_V * L + j], w[W_OMEGA * L + j])
            if code != CAUSE_NONE:
                n_valid[i], cause[i], diverged_at_s[i] = k + 1, code, (k + 1) * dt_s
                w[W_RUNNING * L + j] = 0.0
                n_running -= 1
        k += 1
    for j in range(nl):
        counters[i0 + j, 0] = next_slip
        counters[i0 + j, 1] = pending[j]


def simulate_lanes(ref, k_first, params, memory, settings, outcome, poly_flag) -> None:
    """scalar_loop.simulate_packed's contract, in blocks of LANES robots: one window for the
    batches `covers` accepts, each block advance_block's call, the blocks on
    numba.get_num_threads() threads (advance_block runs without the GIL). Threads of Python,
    not a numba prange: a parallel loop would be compiled again, with the lane loop in it,
    for some seconds of a cold start."""
    n = memory.state.shape[0]
    w, rw = load_blocks(params.pp, params.cp, params.dp, memory.rng, memory.state,
                        outcome.acc, outcome.cause)
    rest = (n, ref, k_first, memory.counters, settings.slip_steps, settings.slip_dx_m,
            settings.slip_dy_m, settings.dt_s, settings.n_steps, settings.steady_step,
            settings.recovery_threshold_m, settings.record, outcome.log, outcome.recovery_s,
            outcome.n_valid, outcome.cause, outcome.diverged_at_s, poly_flag)

    def block(b: int) -> None:
        advance_block(b * LANES, w[b], rw[b], *rest)

    threads = min(w.shape[0], get_num_threads())
    if threads <= 1:
        for b in range(w.shape[0]):
            block(b)
    else:
        with ThreadPoolExecutor(threads) as pool:
            for _ in pool.map(block, range(w.shape[0])):
                pass
    store_blocks(w, rw, memory.rng, memory.state, outcome.acc)
