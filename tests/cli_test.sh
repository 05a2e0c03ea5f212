#!/usr/bin/env bash
# End-to-end test of the command line: good runs write the documented files and columns; every kind of bad
# input exits non-zero with a message naming the problem and leaves no output file behind.
# Usage: cli_test.sh SOURCE_DIR [realtime]: with `realtime` only the run paced to the wall clock (the threaded
# NMPC; ctest label realtime, not under the sanitizers), without it everything else (label cli).
set -u
src=$1
tier=${2:-cli}
bin=${SCARA_BIN:?}
work=$(mktemp -d)
trap '[[ -n ${KEEP_WORK:-} ]] || rm -rf "$work"' EXIT
fail=0
pass=0
py=/usr/bin/python3  # Debian's: starts in 30 ms where a pyenv shim takes 300
[[ -x $py ]] || py=python3
json() {  # json FILE EXPR: the Python expression EXPR of the file's parsed JSON `j` (fails on invalid JSON)
  "$py" -c 'import json, sys; j = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name"; fail=$((fail + 1)); fi
}

if [[ $tier == realtime ]]; then
  # The NMPC with its solver in a thread: the same command, the loop paced to the wall clock (0.5 s).
  "$bin" run --controller mpc --mpc-mode threaded --params "$src/config/scara.yaml" --initial alpha=0.02 \
    --duration 0.5 --output-dir "$work/threaded" > /dev/null 2> "$work/stderr"
  check "run --mpc-mode threaded exits 0" test $? -eq 0
  check "threaded run is paced" test "$(json "$work/threaded/summary.json" 'j["real_time"]')" = True
  check "threaded run reports plan ages" test "$(json "$work/threaded/summary.json" \
    'j["controller_statistics"]["mode"] == "threaded" and "plan_age_s" in j["controller_statistics"]')" = True
  check "threaded run did not fall" test "$(json "$work/threaded/summary.json" 'j["fell"]')" = False

  # The robot link: robot-server and run --robot in two processes (docs/realtime.md). The controller's
  # watchdog and its commands' timeout are widened to 100 ms here: this virtual machine can stall a process for
  # 20 ms now and then, and what these runs check is the two programs working together, not the watchdogs
  # (robot_loopback_test and the kill -9 below check those).
  sed -e 's/watchdog_samples: 10 /watchdog_samples: 50 /' -e 's/command_timeout: 0.02 /command_timeout: 0.1  /' \
    "$src/config/scara.yaml" > "$work/patient.yaml"
  check "test setup: patient.yaml differs" test "$(diff "$src/config/scara.yaml" "$work/patient.yaml" | grep -c '^>')" -eq 2
  start_server() {  # start_server NAME ARGS...: robot-server on a free port; sets $port and $server_pid
    local name=$1; shift
    "$bin" robot-server --params "$src/config/scara.yaml" --bind 127.0.0.1:0 --summary "$work/$name.json" \
      --priority 60 "$@" 2> "$work/$name.err" &
    server_pid=$!
    port=
    for _ in $(seq 100); do
      port=$(sed -n 's/.*listening on udp:\/\/127.0.0.1:\([0-9]*\).*/\1/p' "$work/$name.err")
      [[ -n $port ]] && break
      sleep 0.05
    done
  }
  start_server server_lqr --scenario "$src/experiments/scenarios/tilt_recovery.yaml" --duration 5
  "$bin" run --robot "udp://127.0.0.1:$port" --controller lqr --params "$work/patient.yaml" \
    --scenario "$src/experiments/scenarios/tilt_recovery.yaml" --duration 4 --output-dir "$work/robot_lqr" \
    > /dev/null 2> "$work/stderr"
  check "run --robot exits 0 after its duration" test $? -eq 0
  wait "$server_pid"
  check "robot-server exits 0" test $? -eq 0
  check "run --robot: the LQR balanced over the link" \
    test "$(json "$work/robot_lqr/summary.json" 'j["balanced"] and j["stop_reason"] == "duration"')" = True
  check "run --robot: log.csv has the link's columns" \
    grep -q "^t,seq,flags,q1_sensor,.*,tau_applied2,lateness,latency,late,law,phase$" "$work/robot_lqr/log.csv"
  check "robot-server: no safe torque off while the controller ran" \
    test "$(json "$work/server_lqr.json" 'j["first_stop_cause"] == ""')" = True

  # The arm alone over the link (robot-server --no-pendulum): the inertia excitation drives it through the
  # identification's session, never resetting it, and the robot reports no limit.
  start_server server_arm --no-pendulum --duration 30
  "$bin" identify inertia --params "$work/patient.yaml" --robot "udp://127.0.0.1:$port" --duration 10 \
    --output "$work/robot_inertia.yaml" > /dev/null 2> "$work/stderr"
  check "identify inertia --robot exits 0" test $? -eq 0
  kill -INT "$server_pid"
  wait "$server_pid"
  check "identify inertia --robot writes the base parameters" \
    grep -q "on udp://127.0.0.1:$port" "$work/robot_inertia.yaml"
  check "robot-server --no-pendulum: no limit, no fall" \
    test "$(json "$work/server_arm.json" 'j["safe_torque_off_trips"]["limit"] == 0 and not j["fell"]')" = True

  # kill -9 of the controller: the robot latches safe torque off within the last command's timeout (20 ms)
  # plus one sample.
  start_server server_kill --duration 3
  "$bin" run --robot "udp://127.0.0.1:$port" --controller lqr --params "$src/config/scara.yaml" --duration 10 \
    --output-dir "$work/robot_killed" > /dev/null 2>&1 &
  run_pid=$!
  sleep 1
  kill -9 "$run_pid"
  wait "$server_pid"
  check "robot-server: safe torque off by timeout after kill -9" \
    test "$(json "$work/server_kill.json" 'j["first_stop_cause"]')" = timeout
  check "robot-server: stopped within the timeout plus one sample" test "$(json "$work/server_kill.json" \
    '0.02 - 1e-9 <= j["first_stop_time"] - j["last_command_time"] <= 0.022 + 1e-9')" = True
  check "the killed controller left no output" test ! -e "$work/robot_killed/summary.json"

  # No robot there: the controller gives up after its connect timeout with exit code 3.
  "$bin" run --robot udp://127.0.0.1:9 --params "$src/config/scara.yaml" --duration 1 \
    --output-dir "$work/robot_none" > /dev/null 2> "$work/stderr"
  check "run --robot without a robot exits 3, got $?" test $? -eq 3
  check "... saying so" grep -q "no state from the robot at udp://127.0.0.1:9" "$work/stderr"
  echo "$pass passed, $fail failed"
  test "$fail" -eq 0
  exit
fi

printf 't,tau1,tau2\n0,2.0,0.5\n0.1,-2.0,0.0\n' > "$work/tau.csv"

# A good run.
"$bin" simulate --params "$src/config/scara.yaml" --initial q2=1.5,alpha=0.01,beta=-0.02 \
  --torque-csv "$work/tau.csv" --duration 0.2 --output "$work/out.csv" > "$work/stdout" 2> "$work/stderr"
check "good run exits 0" test $? -eq 0
check "output written" test -s "$work/out.csv"
header=$(head -1 "$work/out.csv")
check "header starts with the documented columns" \
  test "${header:0:78}" = "t,q1,q2,dq1,dq2,alpha,beta,dalpha,dbeta,tau1,tau2,ee_x,ee_y,tip_x,tip_y,tip_z,"
rows=$(($(wc -l < "$work/out.csv") - 1))
check "one row per 2 ms (101 rows for 0.2 s), got $rows" test "$rows" -eq 101
second=$(sed -n 3p "$work/out.csv" | cut -d, -f1)
check "second row at t = 0.002" test "$second" = "0.002"
q2=$(sed -n 2p "$work/out.csv" | cut -d, -f3)
check "initial q2 is 1.5" test "$q2" = "1.5"
check "sensor columns are written" grep -q "enc_q1,enc_q2,tilt_alpha_E,tilt_beta_E" "$work/out.csv"
# A duration off the output grid ends with a row at the duration.
"$bin" simulate --params "$src/config/scara.yaml" --initial q2=1.5 --torque-csv "$work/tau.csv" --duration 0.011 \
  --output "$work/offgrid.csv" > /dev/null 2>&1
check "off-grid duration: last row at 0.011" test "$(tail -1 "$work/offgrid.csv" | cut -d, -f1)" = "0.011"

# --ideal and --dt-out.
"$bin" simulate --ideal --params "$src/config/scara.yaml" --initial q2=1.5 --torque-csv "$work/tau.csv" \
  --duration 0.1 --dt-out 0.01 --output "$work/ideal.csv" > /dev/null 2>&1
check "--ideal --dt-out 0.01 gives 11 rows" test "$(($(wc -l < "$work/ideal.csv") - 1))" -eq 11

# Bad inputs: non-zero exit, a message naming the key or argument, no output file.
expect_error() {  # expect_error NAME PATTERN ARGS...
  local name=$1 pattern=$2; shift 2
  rm -f "$work/bad.csv"
  "$bin" simulate "$@" --output "$work/bad.csv" > "$work/stdout" 2> "$work/stderr"
  local rc=$?
  check "$name: non-zero exit" test $rc -ne 0
  check "$name: message matches '$pattern'" grep -q -- "$pattern" "$work/stderr"
  check "$name: no output file" test ! -e "$work/bad.csv"
}
sed 's/mass: 8.0/mass: -8.0/' "$src/config/scara.yaml" > "$work/neg_mass.yaml"
expect_error "negative mass" "robot.link1.mass" --params "$work/neg_mass.yaml" --torque-csv "$work/tau.csv" --duration 0.1
sed 's/  substep: 1.0e-4.*//' "$src/config/scara.yaml" > "$work/missing.yaml"
expect_error "missing key" "missing key 'plant.substep'" --params "$work/missing.yaml" --torque-csv "$work/tau.csv" --duration 0.1
expect_error "missing file" "nope.yaml" --params "$work/nope.yaml" --torque-csv "$work/tau.csv" --duration 0.1
printf 't,tau1\n0,1\n' > "$work/badtau.csv"
expect_error "bad torque header" "t,tau1,tau2" --params "$src/config/scara.yaml" --torque-csv "$work/badtau.csv" --duration 0.1
expect_error "unknown initial state" "unknown state 'gamma'" --params "$src/config/scara.yaml" --initial gamma=1 \
  --torque-csv "$work/tau.csv" --duration 0.1
expect_error "bad initial value" "'alpha' needs a finite number" --params "$src/config/scara.yaml" --initial alpha=abc \
  --torque-csv "$work/tau.csv" --duration 0.1
expect_error "initial tilt beyond fall limit" "fall_tilt" --params "$src/config/scara.yaml" --initial alpha=1.0 \
  --torque-csv "$work/tau.csv" --duration 0.1
expect_error "negative duration" "--duration" --params "$src/config/scara.yaml" --torque-csv "$work/tau.csv" --duration -1
expect_error "missing required option" "torque-csv" --params "$src/config/scara.yaml" --duration 0.1
# An output folder that does not exist.
"$bin" simulate --params "$src/config/scara.yaml" --torque-csv "$work/tau.csv" --duration 0.1 \
  --output "$work/no/such/dir/out.csv" > /dev/null 2> "$work/stderr"
check "missing output folder: non-zero exit" test $? -ne 0
check "missing output folder: named" grep -q "does not exist" "$work/stderr"

# A fall ends the run early but still writes the rows up to it.
"$bin" simulate --ideal --params "$src/config/scara.yaml" --initial q2=1.5,alpha=0.1 --torque-csv "$work/tau.csv" \
  --duration 5 --output "$work/fall.csv" > "$work/stdout" 2>&1
check "fall: exit 0" test $? -eq 0
check "fall: event reported" grep -q "pendulum_fallen" "$work/stdout"
check "fall: fewer rows than 5 s" test "$(wc -l < "$work/fall.csv")" -lt 2500

"$bin" simulate --help > "$work/help" 2>&1
for opt in --params --ideal --initial --torque-csv --duration --output --dt-out; do
  check "--help explains $opt" grep -q -- "$opt" "$work/help"
done

# The closed loop: run writes log.csv and summary.json with the documented fields.
"$bin" run --controller lqr --params "$src/config/scara.yaml" --initial alpha=0.05,beta=-0.04 --duration 6 \
  --output-dir "$work/run" > "$work/stdout" 2> "$work/stderr"
check "run exits 0" test $? -eq 0
for key in balanced fell max_tilt rms_tilt final_pivot_error max_workspace_violation max_torque events compute_time_s \
  balance_criterion; do
  check "summary.json has $key" test "$(json "$work/run/summary.json" "'$key' in j")" = True
done
check "run balanced" test "$(json "$work/run/summary.json" 'j["balanced"]')" = True
check "log.csv has 3001 rows" test "$(($(wc -l < "$work/run/log.csv") - 1))" -eq 3001
if /usr/bin/python3 -c "import matplotlib" 2> /dev/null; then  # the run's plot reads every column it knows
  /usr/bin/python3 "$src/scripts/plot_run.py" "$work/run/log.csv" "$work/run.png" "cli_test" > /dev/null 2>&1
  check "plot_run.py plots the run's log" test -s "$work/run.png"
fi
check "log.csv names the law of every sample (lqr)" \
  test "$(awk -F, 'NR == 1 { ok = $NF == "law" } NR > 1 && $NF != "lqr" { ok = 0 } END { print ok }' "$work/run/log.csv")" -eq 1
"$bin" lqr --params "$src/config/scara.yaml" > "$work/lqr.json"
check "lqr prints K for both planes" test "$(json "$work/lqr.json" 'sum(len(p["K"][0]) for p in j["planes"])')" -eq 8
# A scenario path with a quote and a backslash is written into summary.json as a valid JSON string.
cp "$src/experiments/scenarios/push.yaml" "$work/we\"ird\\name.yaml"
"$bin" run --params "$src/config/scara.yaml" --scenario "$work/we\"ird\\name.yaml" --duration 0.1 \
  --output-dir "$work/weird" > /dev/null 2>&1
check "a quoted path is escaped in summary.json" \
  test "$(json "$work/weird/summary.json" 'j["scenario"]')" = "$work/we\"ird\\name.yaml"
# Bad scenario: named, non-zero exit, no output folder contents.
printf 'duration: 5\ninitial: {pivot: [2.0, 0.0], elbow: positive, dq: [0, 0], tilt: [0, 0], tilt_rate: [0, 0]}\nsetpoint: [0.45, 0.3]\ndisturbances: []\nsensors: nominal\n' > "$work/bad_scenario.yaml"
"$bin" run --params "$src/config/scara.yaml" --scenario "$work/bad_scenario.yaml" --output-dir "$work/badrun" > /dev/null 2> "$work/stderr"
check "bad scenario: non-zero exit" test $? -ne 0
check "bad scenario: names the key" grep -q "initial.pivot" "$work/stderr"
check "bad scenario: no log written" test ! -e "$work/badrun/log.csv"
"$bin" run --controller pid --params "$src/config/scara.yaml" --output-dir "$work/badrun" > /dev/null 2> "$work/stderr"
check "unknown controller: named" grep -q "unknown controller 'pid'" "$work/stderr"
"$bin" run --controller mpc --mpc-mode parallel --params "$src/config/scara.yaml" --output-dir "$work/badrun" \
  > /dev/null 2> "$work/stderr"
check "unknown --mpc-mode: non-zero exit" test $? -ne 0
check "unknown --mpc-mode: named" grep -q -- "--mpc-mode" "$work/stderr"

# Injected solver faults: the NMPC's fallback serves those samples; bad specifications are named.
# 40 failed solves from the first on: the start-up solve's plan serves their samples while it is younger than
# max_plan_age (0.05 s, 25 samples), then the LQR's command, then the NMPC's own solves.
"$bin" run --controller mpc --params "$src/config/scara.yaml" --initial alpha=0.02 --duration 0.1 \
  --solver-fault fail:40 --output-dir "$work/solverfault" > /dev/null 2>&1
check "run --solver-fault exits 0" test $? -eq 0
check "run --solver-fault: 40 failed solves, 10 to 15 of their samples served by the LQR" test "$(json \
  "$work/solverfault/summary.json" 'j["controller_statistics"]["failures"] == 40 and \
  10 <= j["controller_statistics"]["fallback_samples"] <= 15')" = True
check "run --solver-fault: the plan first, then the LQR, then the NMPC" test \
  "$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "law") c = i; next } { print $c }' \
    "$work/solverfault/log.csv" | uniq | tr '\n' ' ')" = "plan lqr mpc "
check "run --controller mpc: solves.csv has one row per sample, in order" test "$(awk -F, \
  'NR == 1 { ok = $0 == "sample,status,iterations,solve_time,deadline,callback_time,warm_started,prepared,applied,workspace_slack,max_violation"; next }
   $1 != NR - 2 { ok = 0 } END { print ok, NR - 1 }' "$work/solverfault/solves.csv")" \
  = "1 $(($(wc -l < "$work/solverfault/log.csv") - 1))"
check "solves.csv: the 40 injected failures, unusable, then usable solves within their deadline" test "$(awk -F, \
  'NR == 1 { next } { u = $2 == "success" || $2 == "acceptable"; ok = ok && u == (NR > 41) && $9 == u && $5 > 0 \
   && (!u || $4 <= $5 && $3 >= 1) } BEGIN { ok = 1 } END { print ok }' \
  "$work/solverfault/solves.csv")" -eq 1
check "run --controller lqr: no solves.csv" test ! -e "$work/run/solves.csv"
for bad in "lqr stall:5" "mpc wobble:3" "mpc fail:0" "mpc stall:2:-1" "mpc fail"; do
  set -- $bad
  "$bin" run --controller "$1" --solver-fault "$2" --params "$src/config/scara.yaml" --duration 0.01 \
    --output-dir "$work/badfault" > /dev/null 2> "$work/stderr"
  check "--solver-fault $2 with $1: exit 1" test $? -eq 1
  check "--solver-fault $2 with $1: named" grep -q -- "--solver-fault" "$work/stderr"
done

# The safe stop in simulation, when asked for: from 0.3 rad the LQR runs the pivot out of the workspace, the
# supervisor brakes and ends the run.
"$bin" run --safe-stop --params "$src/config/scara.yaml" --initial alpha=0.3 --duration 5 \
  --output-dir "$work/safestop" > /dev/null 2>&1
check "run --safe-stop exits 0" test $? -eq 0
check "run --safe-stop: stopped early by a trigger" test "$(json "$work/safestop/summary.json" \
  'j["safe_stop"]["stop_reason"] in ("workspace", "tilt", "joint_limit") and j["duration"] < 5')" = True
"$bin" run --params "$src/config/scara.yaml" --initial alpha=0.3 --duration 0.5 --output-dir "$work/nostop" \
  > /dev/null 2>&1
check "run without --safe-stop: none in the summary, the whole duration" test "$(json "$work/nostop/summary.json" \
  '"safe_stop" not in j and abs(j["duration"] - 0.5) < 1e-9')" = True
# The robot link's arguments: each error named with exit 1, nothing written.
for bad in "run --rearm" "run --robot udp://127.0.0.1" "run --robot udp://robot.lab:7700" \
           "run --robot udp://127.0.0.1:7700 --initial alpha=0.1"; do
  # shellcheck disable=SC2086
  "$bin" $bad --params "$src/config/scara.yaml" --output-dir "$work/badrobot" > /dev/null 2> "$work/stderr"
  rc=$?
  check "$bad: exit 1, got $rc" test "$rc" -eq 1
  check "$bad: a message" grep -q "error: " "$work/stderr"
  check "$bad: no output" test ! -e "$work/badrobot"
done
for bad in "--duration 0" "--bind 127.0.0.1:99999" "--faults $work/missing_faults.yaml"; do
  # shellcheck disable=SC2086
  "$bin" robot-server $bad --params "$src/config/scara.yaml" > /dev/null 2> "$work/stderr"
  rc=$?
  check "robot-server $bad: exit 1, got $rc" test "$rc" -eq 1
  check "robot-server $bad: a message" grep -q "error: " "$work/stderr"
done
printf 'seed: 1\nlink: {to_robot: {loss: 2}}\n' > "$work/bad_faults.yaml"
"$bin" robot-server --params "$src/config/scara.yaml" --faults "$work/bad_faults.yaml" > /dev/null 2> "$work/stderr"
check "bad fault file: exit 1" test $? -eq 1
check "bad fault file: names the key and the rule" grep -q "link.to_robot.loss.*probability" "$work/stderr"

# Friction identification: the polygon file, usable by run --friction.
"$bin" identify friction --params "$src/config/scara.yaml" --repeats 1 --levels 6 --breakaway-positions 2 \
  --output "$work/friction.yaml" --plots "$work/fid" > "$work/stdout" 2> "$work/stderr"
check "identify friction exits 0" test $? -eq 0
check "identify friction states the campaign's expected time first" \
  grep -q "^identify friction: 32 runs, expected .* min of robot time" "$work/stdout"
check "identify friction reports the campaign's time" grep -q "^campaign on the simulated robot of .*: 32 runs" "$work/stdout"
check "friction file has both joints" test "$(grep -c 'joint[12]: {velocity' "$work/friction.yaml")" -eq 2
check "identify writes its data" test -s "$work/fid/measurements.csv" -a -s "$work/fid/polygon.csv" -a -s "$work/fid/summary.json"
check "identify's summary names its source and both joints" \
  test "$(json "$work/fid/summary.json" '(j["source"], len(j["joints"]), j["polygon"], j["campaign"]["runs_done"])')" = "('the simulated robot of $src/config/scara.yaml', 2, 'anchored', 32)"
if /usr/bin/python3 -c "import matplotlib" 2> /dev/null; then
  check "identify --plots draws the figure" test -s "$work/fid/friction_identification.png"
fi
# The recorded measurement refits to the same polygon; a file that is not a measurement is named.
check "the measurement file names the robot and the plan" \
  test "$(grep -c -e '^# robot: the simulated robot of ' -e '^# plan: joint 1: 1 repeats of 6 levels' "$work/fid/measurements.csv")" -eq 2
"$bin" identify friction --measurements "$work/fid/measurements.csv" --output "$work/refit.yaml" > /dev/null 2>&1
check "the refitted friction file names where it was measured" \
  grep -q "measured on the simulated robot of" "$work/refit.yaml"
check "identify --measurements refits the same polygon" \
  test "$(grep joint "$work/refit.yaml")" = "$(grep joint "$work/friction.yaml")"
"$bin" identify friction --measurements "$work/tau.csv" --output "$work/f3.yaml" > /dev/null 2> "$work/stderr"
check "identify on a torque file: non-zero exit" test $? -ne 0
check "identify on a torque file: named" grep -q "tau.csv:1: not a friction measurement" "$work/stderr"
check "identify on a torque file: no file" test ! -e "$work/f3.yaml"
head -4 "$work/fid/measurements.csv" > "$work/few.csv"
"$bin" identify friction --measurements "$work/few.csv" --output "$work/f4.yaml" > /dev/null 2> "$work/stderr"
check "identify on too few points: named" grep -q "few.csv, joint 1.*too few" "$work/stderr"
check "identify on too few points: no file" test ! -e "$work/f4.yaml"
"$bin" run --params "$src/config/scara.yaml" --friction "$work/friction.yaml" --duration 2 --output-dir "$work/runf" > /dev/null 2>&1
check "run --friction uses the identified file" test $? -eq 0
printf 'friction_compensation:\n  joint1: {velocity: [1, 2, 3], torque: [1, 2, 3]}\n' > "$work/badfriction.yaml"
"$bin" run --params "$src/config/scara.yaml" --friction "$work/badfriction.yaml" --output-dir "$work/runbad" > /dev/null 2> "$work/stderr"
check "bad friction file: named" grep -q "friction_compensation.joint1.velocity" "$work/stderr"
"$py" - "$src/config/scara.yaml" "$work/nofriction.yaml" <<'PY'
import re, sys
s = open(sys.argv[1]).read()
s = re.sub(r"  friction:  .*\n(    .*\n)+?  elasticity", "  friction: none\n  elasticity", s)
open(sys.argv[2], "w").write(s)
PY
# A limit hit mid-campaign (joint 1's velocity limit below the faster levels): the safe stop brakes the arm,
# the runs so far are written, the message names the run and the trigger, no friction file, exit 4.
sed 's/velocity_limit: \[7.0, 7.0\]/velocity_limit: [0.6, 7.0]/' "$src/config/scara.yaml" > "$work/slow.yaml"
"$bin" identify friction --params "$work/slow.yaml" --repeats 1 --levels 4 --output "$work/f5.yaml" > /dev/null 2> "$work/stderr"
check "identify stopped by a limit: exit 4" test $? -eq 4
check "identify stopped by a limit: names the run and the trigger" \
  grep -q "stopped during joint 1 steady .* velocity_limit" "$work/stderr"
check "identify stopped by a limit: the runs so far written" test "$(grep -c '^steady,1' "$work/f5.yaml.measurements.csv")" -gt 2
check "identify stopped by a limit: no friction file" test ! -e "$work/f5.yaml"
"$bin" identify friction --params "$src/config/scara.yaml" --levels 1 --output "$work/f6.yaml" > /dev/null 2> "$work/stderr"
check "identify --levels 1: named" grep -q "torque levels (--levels) must lie in \[2, 100\], got 1" "$work/stderr"
"$bin" identify friction --params "$src/config/scara.yaml" --robot udp://127.0.0.1:0 --output "$work/f7.yaml" > /dev/null 2> "$work/stderr"
check "identify --robot with port 0: named" grep -q -- "--robot" "$work/stderr"
"$bin" identify friction --params "$work/nofriction.yaml" --output "$work/f2.yaml" > /dev/null 2> "$work/stderr"
check "identify without plant friction: non-zero exit" test $? -ne 0
check "identify without plant friction: named" grep -q "plant.friction" "$work/stderr"
check "identify without plant friction: no file" test ! -e "$work/f2.yaml"

# Fig. 7: the compensation experiment writes its data; bad options are named and write nothing.
SCARA_PYTHON=/bin/false "$bin" experiment compensation --params "$src/config/scara.yaml" --friction "$work/friction.yaml" \
  --duration 3 --plots "$work/comp" > "$work/stdout" 2> /dev/null
check "experiment compensation exits 0" test $? -eq 0
check "experiment compensation writes its data" test -s "$work/comp/compensation.csv" -a -s "$work/comp/summary.json"
check "experiment compensation reports three cases" test "$(grep -c 'mean relative deviation' "$work/stdout")" -eq 3
check "experiment compensation's summary has the three cases" \
  test "$(json "$work/comp/summary.json" '[c["friction"] for c in j["cases"]]')" = "['none', 'polygon', 'true_law']"
"$bin" experiment compensation --params "$src/config/scara.yaml" --amplitude 3.0,0.4 --plots "$work/comp2" > /dev/null 2> "$work/stderr"
check "compensation beyond the joint range: named" grep -q "joint 1 reference .* leaves the joint range" "$work/stderr"
check "compensation beyond the joint range: no output" test ! -e "$work/comp2/summary.json"
"$bin" experiment compensation --params "$src/config/scara.yaml" --frequency 1 --plots "$work/comp3" > /dev/null 2> "$work/stderr"
check "compensation with one frequency: named" grep -q -- "--frequency: expected two positive values" "$work/stderr"

# Inertial parameters: the YAML file with the base parameters; a bad noise list is named and writes nothing.
SCARA_PYTHON=/bin/false "$bin" identify inertia --params "$src/config/scara.yaml" --duration 10 --noise 1e-3 \
  --output "$work/inertia.yaml" --plots "$work/inertia" > /dev/null 2>&1
check "identify inertia exits 0" test $? -eq 0
check "identify inertia writes the base parameters" grep -q "base_parameters: {theta: \[" "$work/inertia.yaml"
check "identify inertia writes the sweep" test "$(wc -l < "$work/inertia/noise_sweep.csv")" -eq 3
check "identify inertia's summary has the sweep" \
  test "$(json "$work/inertia/summary.json" '[c["sensing"] for c in j["noise_sweep"]]')" = "['exact', 'encoder']"
"$bin" identify inertia --params "$src/config/scara.yaml" --noise 1e-3,abc --output "$work/i2.yaml" > /dev/null 2> "$work/stderr"
check "identify inertia bad noise: named" grep -q -- "--noise: expected comma-separated values" "$work/stderr"
check "identify inertia bad noise: no file" test ! -e "$work/i2.yaml"

# The experiment suite: a campaign, its report, the Slurm scripts' shards merged, bad files refused.
small="$src/tests/data/experiment_small.yaml"
"$bin" experiment run "$small" --output-dir "$work/campaign" --jobs 2 > "$work/stdout" 2> "$work/stderr"
check "experiment run exits 0" test $? -eq 0
check "experiment run says what it did" grep -q "4 of 4 cases finished (4 ok" "$work/stdout"
check "experiment run is quiet off a terminal" test ! -s "$work/stderr"
check "experiment run writes one row per case" test "$(wc -l < "$work/campaign/results.csv")" -eq 5
check "experiment run: 0.45 rad falls" test "$(json "$work/campaign/results.json" \
  '[r["metrics"]["fell"] for r in j["rows"]]')" = "[0.0, 0.0, 1.0, 1.0]"
"$bin" experiment run "$small" --output-dir "$work/campaign" > "$work/stdout" 2>&1
check "experiment run resumes a finished campaign" grep -q "4 of 4 cases finished" "$work/stdout"
if "$py" -c "import matplotlib, yaml" 2> /dev/null; then
  "$bin" experiment report "$work/campaign" > /dev/null 2> "$work/stderr"
  check "experiment report exits 0" test $? -eq 0
  check "experiment report writes report.md" grep -q "^## All cases" "$work/campaign/report.md"
  check "experiment report draws its figures" test "$(ls "$work/campaign/figures" | wc -l)" -eq 3
fi
if "$py" -c "import matplotlib, yaml" 2> /dev/null; then
  # A word-valued axis in a heat map, and a campaign in which every case failed (a timeout too short).
  sed -e "s|\.\./\.\./|$src/|" -e 's/^sweep:$/sweep:\n  - {key: robot.control.mpc.hessian, values: [gauss_newton, exact]}/' \
    -e 's/^report:$/report:\n  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: robot.control.mpc.hessian, metric: fell, title: F}/' \
    "$small" > "$work/words.yaml"
  "$bin" experiment run "$work/words.yaml" --output-dir "$work/words" > /dev/null 2>&1
  "$bin" experiment report "$work/words" > /dev/null 2> "$work/stderr"
  check "experiment report: a heat map over a word axis" grep -q "^| gauss_newton | 0 | 1 |" "$work/words/report.md"
  "$bin" experiment run "$small" --output-dir "$work/all_failed" --case-timeout 0.001 > /dev/null 2>&1
  check "experiment run: every case timed out" test "$(json "$work/all_failed/results.json" \
    '[r["status"] for r in j["rows"]]')" = "['timeout', 'timeout', 'timeout', 'timeout']"
  "$bin" experiment report "$work/all_failed" > /dev/null 2> "$work/stderr"
  check "experiment report on a campaign without a finished case" grep -q "No case finished" "$work/all_failed/report.md"
fi
"$bin" experiment report "$work" > /dev/null 2> "$work/stderr"
check "experiment report on a non-campaign: named" grep -q "not a campaign folder" "$work/stderr"
for i in 1 2; do  # the Slurm array job's tasks, run here one after the other
  SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=2 EXP=$small OUT=$work/slurm SCARA_BIN=$bin SLURM_CPUS_PER_TASK=1 \
    bash "$src/experiments/slurm/campaign.sbatch" > /dev/null 2>&1
  check "slurm task $i exits 0" test $? -eq 0
done
OUT=$work/slurm SHARDS=2 SCARA_BIN=$bin SCARA_PYTHON=/bin/false bash "$src/experiments/slurm/merge.sbatch" \
  > /dev/null 2> "$work/stderr"
check "slurm merge joins the shards" test "$(wc -l < "$work/slurm/merged/results.csv")" -eq 5
check "slurm merge: the same rows as one campaign" \
  diff <(cut -d, -f1-5,7- "$work/slurm/merged/results.csv") <(cut -d, -f1-5,7- "$work/campaign/results.csv")
"$bin" experiment merge "$work/slurm/shard_1" --output-dir "$work/half" > /dev/null 2> "$work/stderr"
check "experiment merge with a shard missing: refused" grep -q "2 of the 4 cases are in none" "$work/stderr"
check "experiment merge refused: nothing written" test ! -e "$work/half/results.csv"
sed 's/values: \[0.05, 0.45\]/values: []/' "$small" > "$work/empty.yaml"
"$bin" experiment run "$work/empty.yaml" --output-dir "$work/empty" > /dev/null 2> "$work/stderr"
check "experiment run empty sweep: exit 1" test $? -eq 1
check "experiment run empty sweep: key and line named" grep -q "empty.yaml:10: key 'sweep\[0\].values'" "$work/stderr"
check "experiment run empty sweep: nothing written" test ! -e "$work/empty"
sed -e 's/initial.tilt\[0\]"/initial.tilts[0]"/g' -e "s|\.\./\.\./|$src/|" "$small" > "$work/path.yaml"
"$bin" experiment run "$work/path.yaml" --output-dir "$work/path" > /dev/null 2> "$work/stderr"
check "experiment run unknown path: named with its line" \
  grep -q "path.yaml:10: 'scenario.initial.tilts\[0\]': the key 'tilts' does not exist" "$work/stderr"
check "experiment run unknown path: nothing written" test ! -e "$work/path"
"$bin" experiment run "$small" --output-dir "$work/shard" --shard 3/2 > /dev/null 2> "$work/stderr"
check "experiment run bad shard: named" grep -q -- "--shard: expected I/N" "$work/stderr"

echo "$pass passed, $fail failed"
test "$fail" -eq 0
