#!/bin/bash
# The lessons in the sandbox (gui test): every lesson of lessons/ is opened under Xvfb and
# walked step by step (--lesson-step K: each step shown, applied to pipeline A and measured
# before the next), every second one in Czech. To stay within about a minute (the measurement
# is the headless lesson's, some take half a minute a step on 2 cores), the lessons named in
# RAD_GUI_LESSONS_FULL (default: 01_furnace 02_pipeline 10_gauss_seidel_vs_jacobi 11_unshot_energy; "all":
# every one) are walked to their last step, the others only opened (step 1 shown, nothing
# run). From the state JSON beside the screenshot: each step's narration was the one drawn
# while it was shown (the lesson file's text in that language), every quantity of the steps
# walked arrived as a finite number and after the last step the claim was checked, the panel
# shows the step walked to (or the first), and the view that step points at is on screen;
# sandbox-screenshot-check then checks the pixels of the narration panel and of that view
# (rendered: not blank, not black).
#   run_gui_lessons.sh SANDBOX CHECKER SOURCE_DIR OUTDIR
set -u
sandbox=$1 checker=$2 source=$3 out=$4
rm -rf "$out" && mkdir -p "$out"
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer
failed=0 count=0
for folder in "$source"/lessons/[0-9][0-9]_*/; do
    folder=${folder%/}
    [ -f "$folder/lesson.json" ] || continue
    slug=$(basename "$folder")
    lang=en
    [ $((count % 2)) -eq 1 ] && lang=cs
    count=$((count + 1))
    steps=$(jq '.steps | length' "$folder/lesson.json")
    full=${RAD_GUI_LESSONS_FULL-01_furnace 02_pipeline 10_gauss_seidel_vs_jacobi 11_unshot_energy}
    case " $full " in *" $slug "*|*" all "*) ;; *) steps=0 ;; esac
    dir="$out/$slug"
    mkdir -p "$dir"
    start=$(date +%s.%N)
    run_retrying_lsan_tracer "$dir/log.txt" xvfb-run -a -s "-screen 0 1920x1080x24" "$sandbox" --lesson "$folder" \
        --lesson-step "$steps" --lang "$lang" --frames 2 --timeout 120 --screenshot "$dir/shot.png" >/dev/null
    seconds=$(echo "$(date +%s.%N) - $start" | bc)
    if [ $status -ne 0 ]; then
        echo "FAIL  $slug: radiosity-sandbox exited with $status"; cat "$dir/log.txt"; failed=1; continue
    fi
    python3 - "$folder/lesson.json" "$dir/shot.json" "$lang" "$slug" "$seconds" "$steps" <<'PY' || failed=1
import json, math, sys
lesson = json.load(open(sys.argv[1])); state = json.load(open(sys.argv[2])); lang, slug, seconds = sys.argv[3:6]
walked = int(sys.argv[6])
bad = []
l = state.get("lesson")
if not l:
    print(f"FAIL  {slug}: no lesson in the state JSON"); sys.exit(1)
all_steps = lesson["steps"]
steps = all_steps[:walked]
if l["id"] != slug: bad.append(f"lesson id {l['id']}")
if l["language"] != lang: bad.append(f"language {l['language']}, expected {lang}")
if l["title"] != lesson["title"][lang]: bad.append("the title is not the lesson's")
walk = l["walk"]
if [w["step"] for w in walk] != list(range(1, len(steps) + 1)):
    bad.append(f"steps walked {[w['step'] for w in walk]}, expected 1..{len(steps)}")
for w in walk:
    k = w["step"] - 1
    if 0 <= k < len(steps) and w["narration"] != steps[k]["narration"][lang]:
        bad.append(f"step {w['step']}: the narration drawn is not the step's ({w['narration'][:40]}...)")
    for s in steps[: k + 1]:  # the numbers of every step so far arrived while it was shown
        for name in list(s.get("measure", {})) + list(s.get("derive", {})):
            if name not in w["measured"]: bad.append(f"step {w['step']}: {name} not measured")
names = [n for s in steps for n in list(s.get("measure", {})) + list(s.get("derive", {}))]
for name in names:
    v = l["values"].get(name)
    numbers = v if isinstance(v, list) else [v]
    if v is None or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in numbers):
        bad.append(f"{name} = {v}")
if walked == len(all_steps) and not l["claim"]["checked"]: bad.append("the claim was not checked")
if l["error"]: bad.append("error: " + l["error"])
shown = max(walked, 1)  # opened only: the first step
if l["step"] != shown or l["narration"] != all_steps[shown - 1]["narration"][lang]:
    bad.append(f"the panel does not show step {shown} (it shows step {l['step']})")
h = l["highlighted"]
view = {"scene": "scene", "form_factors": "form_factor_scene", "convergence": "convergence"}.get(h)
if h == "scene" and "figure" in state["views"]:
    view = "figure"  # a step with chosen iterations shows the scene as the figure's tiles
    shown_its = [t["iteration"] for t in state.get("figure", [])]
    want_its = all_steps[shown - 1].get("show", {}).get("iterations", [])
    if shown_its[: len(want_its)] != want_its: bad.append(f"the figure's tiles are at {shown_its}, not {want_its}")
if view and view not in state["views"]:
    bad.append(f"the view pointed at ({h}) is not shown")
for b in bad: print(f"FAIL  {slug}: {b}")
claim = ("held" if l["claim"]["held"] else "not held") if l["claim"]["checked"] else "not yet checked"
print(f"{'PASS' if not bad else 'FAIL'}  {slug} ({lang}): {len(walk)} of {len(all_steps)} steps walked, {len(names)} "
      f"numbers, claim {claim}, pointed at '{h}', {float(seconds):.1f} s")
sys.exit(1 if bad else 0)
PY
    # The pixels of the narration panel and of the view pointed at (the others are the other tests').
    jq '.lesson.highlighted as $h | (.views | has("figure")) as $fig | .views |= with_entries(select(
        .key == "lesson_panel" or .key == $h or ($h == "form_factors" and .key == "form_factor_scene") or
        ($h == "scene" and $fig and (.key | startswith("figure_A_")))))' "$dir/shot.json" >"$dir/panel.json"
    "$checker" "$dir/shot.png" "$dir/panel.json" --expect-view lesson_panel >"$dir/check.txt" 2>&1 ||
        { echo "FAIL  $slug: screenshot check"; cat "$dir/check.txt"; failed=1; }
done
[ $count -gt 0 ] || { echo "FAIL  no lessons under $source/lessons"; exit 1; }
exit $failed
