#!/usr/bin/env bash
# The main job: reproduces the paper end to end with pdp-design and writes
# the pictures and controller files.
#
#   §4.1 (fully actuated manipulator): linearization (Eq. 48), the paper's
#   design (Eqs. 49-53) and the designer's fastest-decay design, the
#   stability chart (Fig. 1) and the nonlinear check (Fig. 3).
#
# Output: out/ (pictures, JSON) and controllers/ (controller files).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
build_release -p designer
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

if command -v rsvg-convert >/dev/null 2>&1; then
    for f in out/*.svg; do rsvg-convert -w 1000 "$f" -o "${f%.svg}.png"; done
fi
step "done: pictures in out/, controller files in controllers/"
ls out
