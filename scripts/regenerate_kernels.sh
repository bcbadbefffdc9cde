#!/usr/bin/env bash
# Regenerates every generated dynamics kernel (crates/core/src/dynamics/generated/*.rs) from
# the structures of the models they serve. Needs python3 with sympy (pip install sympy). A new
# kernel: add its `gen` line, run this script, then list its module in generated/mod.rs.
set -euo pipefail
cd "$(dirname "$0")/.."
sacm=target/release/sacm
# The structures come from `sacm model structure`; when the crate does not build (a kernel's
# new function is already referenced but not generated yet), the last binary serves.
cargo build --release -q -p sacm || { [ -x "$sacm" ] && echo "using the last built $sacm" >&2; }
out=crates/core/src/dynamics/generated
gen() { # module, the generator's flags ("" for none), then the `sacm model structure` arguments
  local module=$1 flags=$2; shift 2
  # shellcheck disable=SC2086 # the flags split into words
  "$sacm" model structure "$@" | python3 scripts/codegen_dynamics.py --module "$module" $flags > "$out/$module.rs"
}
# The thesis arm's links and payloads are symmetric about their frames' x-y plane.
gen thesis_arm --symmetric thesis-arm
gen puma560 "" puma560
gen panda_arm "" models/urdf/panda/panda.urdf --lock panda_finger_joint1=0.02 --lock panda_finger_joint2=0.02
gen ur5 "" models/urdf/ur5/ur5.urdf
