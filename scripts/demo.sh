#!/usr/bin/env bash
# The main job: reproduces the paper end to end with pdp-design and writes
# the pictures and controller files.
#
#   §4.1 (fully actuated manipulator): linearization (Eq. 48), the paper's
#   design (Eqs. 49-53) and the designer's fastest-decay design, the
#   stability chart (Fig. 1) and the nonlinear check (Fig. 3).
#   §4.2 (double inverted pendulum on a cart): step 1 (Eqs. 57-63), the
#   sensitivity inequalities (Eq. 64, Fig. 5), the critical delays and the
#   rightmost-root locus (Fig. 6), the delay choice, a jointly optimized
#   design, the LQR baseline, and the nonlinear comparison (Fig. 7).
#   The stack: the pendulum's PDP design and its LQR baseline run as
#   separate processes over iceoryx2 (plant, sensor noise, controller) on
#   the wall clock at 1 kHz with sensor noise; their run summaries are
#   printed side by side.
#
# Output: out/ (pictures, JSON, run summaries) and controllers/.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
build_stack
PDP="$BIN/pdp-design"
mkdir -p out controllers

step "§4.1: linearize the manipulator (Eq. 48)"
"$PDP" linearize --plant plants/manipulator.toml

step "§4.1: the paper's modal gains (Eq. 51) -> Eqs. 49-53"
"$PDP" fully --plant plants/manipulator.toml --tau 0.1 \
    --modal-kp=-200,-240 --modal-kdp=80,100 --out controllers/manipulator-paper.toml

step "§4.1: the designer's own gains (fastest decay at tau = 0.1 s)"
"$PDP" fully --plant plants/manipulator.toml --tau 0.1 --out controllers/manipulator-fastest.toml

step "Fig. 1: stability chart of mode 1 (k = -23.7834, tau = 0.1 s)"
"$PDP" chart --mass 1 --stiffness=-23.7834 --tau 0.1 --mark=-200,80 --out out/fig1.svg

step "Fig. 3: nonlinear manipulator from theta = (0.1, -0.1) rad, 5 s at 1 kHz"
"$PDP" simulate --plant plants/manipulator.toml \
    --controller controllers/manipulator-paper.toml --controller controllers/manipulator-fastest.toml \
    --initial 0.1,-0.1 --duration 5 --out out/fig3.svg

step "§4.2: linearize the pendulum (Eq. 56: M^-1 K and M^-1 B)"
"$PDP" linearize --plant plants/dip-cart.toml

step "§4.2: the paper's design, Kdp = [13.4, -22.5], tau = 0.14 s (Eqs. 57-64)"
"$PDP" under --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau 0.14 --out controllers/dip-cart-pdp-paper.toml

step "§4.2: the paper's Kdp with the best delay, and Kdp and tau optimized together"
"$PDP" under --plant plants/dip-cart.toml --tau auto --optimize --out controllers/dip-cart-pdp-optimized.toml

step "§4.2: the LQR baseline (Eq. 57, Q = I, r = 1)"
"$PDP" lqr --plant plants/dip-cart.toml --out controllers/dip-cart-lqr.toml

step "beyond the paper: a PDP designed for sensor noise (Kdp and tau for the least predicted angle RMS, decay rate at least 1/s)"
"$PDP" under --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau 0.14 --optimize noise --decay-margin 1 \
    --out controllers/dip-cart-pdp-noise.toml

# The controllers PDP competes with when only the angles are measured: the
# LQR gain on a filtered derivative, and on a Kalman filter (LQG), each
# tuned for the least predicted angle RMS under this machine's timing
# (timing/this-machine.toml, scripts/fit-timing.sh: latency jitter and
# missed commands as a jump-linear system).
step "dip-cart: LQR on a filtered derivative and on a Kalman filter, tuned for this machine's timing"
"$PDP" lqr --plant plants/dip-cart.toml --estimator filtered --timing-model timing/this-machine.toml \
    --out controllers/dip-cart-lqr-filtered.toml
"$PDP" lqr --plant plants/dip-cart.toml --estimator kalman --timing-model timing/this-machine.toml \
    --out controllers/dip-cart-lqg.toml
step "manipulator: LQR, and LQR on a filtered derivative and on a Kalman filter, tuned for this machine's timing"
"$PDP" lqr --plant plants/manipulator.toml --out controllers/manipulator-lqr.toml
"$PDP" lqr --plant plants/manipulator.toml --estimator filtered --timing-model timing/this-machine.toml \
    --out controllers/manipulator-lqr-filtered.toml
"$PDP" lqr --plant plants/manipulator.toml --estimator kalman --timing-model timing/this-machine.toml \
    --out controllers/manipulator-lqg.toml

step "Fig. 5: the feasible region of Eq. (36)"
"$PDP" region --plant plants/dip-cart.toml --out out/fig5.svg

step "Fig. 6: the rightmost root against the delay for three Kdp"
"$PDP" sweep --plant plants/dip-cart.toml --kdp 13.4,-22.5 --kdp 8,-15 --kdp 25,-40 \
    --tau-max 0.3 --points 301 --out out/fig6.svg

step "every controller file, checked by its exact spectrum (an estimator's: the sampled loop's)"
for c in controllers/dip-cart-*.toml; do
    "$PDP" roots --plant plants/dip-cart.toml --controller "$c" --window 0.5
done

step "the sampled loops the stack runs at 1 kHz: spectral radius, decay rate, the lowest stable rate"
"$PDP" sampled --plant plants/dip-cart.toml --controller controllers/dip-cart-pdp-paper.toml \
    --controller controllers/dip-cart-lqr.toml --rate 1000 --min-rate

step "decay against noise: the noise-optimal PDP, LQR on a filtered derivative and LQG as their knobs move (ideal timing, then this machine's)"
"$PDP" pareto --plant plants/dip-cart.toml --margins 0.5,1.5,2.4 --controller controllers/dip-cart-pdp-paper.toml \
    --controller controllers/dip-cart-pdp-optimized.toml --controller controllers/dip-cart-lqr.toml --out out/pareto.svg
"$PDP" pareto --plant plants/dip-cart.toml --margins 0.5,1.5,2.4 --controller controllers/dip-cart-pdp-paper.toml \
    --controller controllers/dip-cart-pdp-optimized.toml --controller controllers/dip-cart-lqr.toml \
    --timing-model timing/this-machine.toml --out out/pareto-this-machine.svg

step "predicted angle RMS at P = 1e-10: ideal timing, then this machine's (jitter and misses)"
for timing in "" "--timing-model timing/this-machine.toml"; do
    # shellcheck disable=SC2086 # $timing is two words or none
    "$PDP" noise --plant plants/dip-cart.toml --position-noise-power 1e-10 --velocity-noise-power 1e-10 $timing \
        --controller controllers/dip-cart-pdp-paper.toml --controller controllers/dip-cart-pdp-noise.toml \
        --controller controllers/dip-cart-lqr.toml --controller controllers/dip-cart-lqr-filtered.toml \
        --controller controllers/dip-cart-lqg.toml
done

step "Fig. 7: nonlinear pendulum from theta = (0.05, 0.05) rad, 10 s at 1 kHz, no noise"
"$PDP" simulate --plant plants/dip-cart.toml --controller controllers/dip-cart-pdp-paper.toml \
    --controller controllers/dip-cart-pdp-optimized.toml --controller controllers/dip-cart-lqr.toml \
    --initial 0.05,0.05 --duration 10 --out out/fig7.svg

step "large structures for the stack: LQR on the 50- and 100-DOF chains, the fastest-decay PDP (tau = 10 ms) on the 20-storey building (matrices not shown)"
"$PDP" lqr --plant plants/chain-50.toml --out controllers/chain-50-lqr.toml | tail -2
"$PDP" lqr --plant plants/chain-100.toml --out controllers/chain-100-lqr.toml | tail -2
"$PDP" fully --plant plants/shear-building-20.toml --tau 0.01 --out controllers/shear-building-20-pdp.toml | tail -2

if command -v rsvg-convert >/dev/null 2>&1; then
    for f in out/*.svg; do rsvg-convert -w 1000 "$f" -o "${f%.svg}.png"; done
fi
# The stack runs are stack files (stacks/README.md): sensor noise of power
# P = 1e-9 (rad^2 s) sampled every 1 ms, i.e. a standard deviation of
# sqrt(P / Ts) = 1e-3 rad on each angle (and 1e-3 rad/s on each angular
# velocity, which only LQR reads). Recording: live to a viewer listening on
# 127.0.0.1:9876 (start one with `rerun`), else to out/*.rrd.
# PDP_RECORD=none turns it off.
viewer_listening() { (exec 3<>/dev/tcp/127.0.0.1/9876) 2>/dev/null; }
record() { # FILE.rrd
    if [ "${PDP_RECORD:-auto}" = none ]; then echo none
    elif viewer_listening; then echo connect
    else echo "save:$1"; fi
}
rm -f out/stack-*.rrd
for run in pdp:"the paper's PDP design" lqr:"the LQR baseline, velocities from the (noisy) sensor" \
    lqr-difference:"LQR without a velocity sensor (backward difference of the noisy angles)"; do
    name=${run%%:*}
    step "the stack (stacks/cart-$name.toml), wall clock at 1 kHz, 10 s, sensor noise: ${run#*:}"
    "$BIN/pdp-stack" run "stacks/cart-$name.toml" --summary "out/stack-$name.json" --record "$(record "out/stack-$name.rrd")"
done
step "the stack carries large structures too (samples sized by the plant), in lockstep: the 20-storey building (20 coordinates, 20 inputs), the 100-DOF chain"
"$BIN/pdp-stack" run stacks/shear-building-20-pdp.toml --set run.mode=lockstep --summary out/stack-building.json
"$BIN/pdp-stack" run stacks/chain-100-lqr.toml --set run.mode=lockstep --summary out/stack-chain-100.json
step "run summaries side by side (steady state: the last 5 s)"
if command -v python3 >/dev/null 2>&1; then
    python3 scripts/lib/compare-summaries.py out/stack-pdp.json out/stack-lqr.json out/stack-lqr-difference.json
else
    cat out/stack-pdp.json out/stack-lqr.json out/stack-lqr-difference.json
fi

step "done: pictures and run summaries in out/, controller files in controllers/"
if ls out/stack-*.rrd >/dev/null 2>&1 && [ "${PDP_RECORD:-auto}" != none ]; then
    echo "recordings: rerun out/stack-pdp.rrd out/stack-lqr.rrd out/stack-lqr-difference.rrd" \
        "(a viewer of Rerun 0.36: pip install rerun-sdk==0.36.3)" >&2
fi
ls out
