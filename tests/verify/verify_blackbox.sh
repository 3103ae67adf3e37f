#!/usr/bin/env bash
# Black-box test of verify (issue 7): simulated drives along the warehouse
# example's main straight under moderate degradations, over the faulty
# installation of examples/install-faulty.json (one defect of each kind) and
# over a correct installation, with several seeds. Every injected defect must
# be found at its strip within one glyph, and nothing else; exit codes 1 and 0.
set -u
GP="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK" && mkdir -p "$WORK"
FAILS=0
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" >/dev/null 2>&1 || { echo "FAIL: gen"; exit 1; }
MODERATE=(--clutter --supersample 2 --blur 0.8 --noise 4 --gradient 0.3 --shadows 1 --jpeg 80)
drive() {  # NAME SEED [INSTALL]
  local name="$1" seed="$2" install="${3:-}"
  local extra=()
  [ -n "$install" ] && extra=(--install "$install")
  "$GP" simulate --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/cart.json" "${extra[@]}" \
    --route main --from 600 --to 9700 --speed 1500 --lateral-wander 6 --yaw-wander 2 --seed "$seed" "${MODERATE[@]}" \
    -o "$WORK/$name" >/dev/null 2>"$WORK/$name.sim.err" || { echo "FAIL: simulate $name: $(cat "$WORK/$name.sim.err")"; FAILS=$((FAILS + 1)); return; }
  "$GP" verify "$WORK/$name" --layout "$WORK/wh/layout.json" -o "$WORK/$name.report" -q
  local rc=$? want=0
  [ -n "$install" ] && want=1
  if [ "$rc" != "$want" ]; then echo "FAIL: verify $name exited $rc, wanted $want"; FAILS=$((FAILS + 1)); fi
  if ! python3 "$SRC/tests/verify/check_report.py" "$WORK/$name.report/report.json" "$WORK/wh/strips.csv" $install; then
    echo "FAIL: $name (seed $seed)"; FAILS=$((FAILS + 1))
  fi
}
for seed in ${FAULTY_SEEDS:-1 2}; do drive "faulty$seed" "$seed" "$SRC/examples/install-faulty.json"; done
for seed in ${GOOD_SEEDS:-3 4}; do drive "good$seed" "$seed"; done
echo "$FAILS failures"
[ "$FAILS" = 0 ]
