#!/usr/bin/env bash
# The 301-point Fig. 6 sweep as the designer computed it before issue 15
# (commit 11203a6: periodic global checks by the dense collocation engine
# that is now `Engine::Baseline`), for the test that the new sweep gives the
# same abscissae to 1e-10 (designer/tests/sweep_reference.rs).
#
# Re-run from a checkout of that commit:
#   cargo build -p designer --release
#   designer/tests/data/make_fig6_sweep_reference.sh target/release/pdp-design
set -euo pipefail
cd "$(dirname "$0")/../../.."
bin=${1:?usage: $0 PATH/TO/pdp-design}
"$bin" sweep --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau-max 0.3 --points 301 --format json |
    python3 -c '
import json, sys
d = json.load(sys.stdin)
out = {"command": "pdp-design sweep --plant plants/dip-cart.toml --kdp 13.4,-22.5 --tau-max 0.3 --points 301 --format json",
       "built_from": "11203a6 (before issue 15)",
       "tau": d["tau"], "abscissa": d["curves"][0]["abscissa"]}
print(json.dumps(out, indent=1))' > designer/tests/data/fig6_sweep_before_issue15.json
