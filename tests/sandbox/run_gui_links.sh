#!/bin/bash
# The hierarchical links view (issue 11, point 2): the Cornell box solved with
# `--mesher none --solver hierarchical`, an element of the floor picked; the screenshot is checked
# (views rendered, not black) and the state JSON says that the links panel lists the element's
# links, per level, and that the scene view draws them.
#   run_gui_links.sh SANDBOX CHECKER OUTDIR ELEMENT
set -u
sandbox=$1 checker=$2 out=$3 element=$4
here=$(dirname "$0")
"$here/run_gui_case.sh" "$sandbox" "$checker" "$out" --mesher none --solver hierarchical --edges \
    --pick "$element" --frames 3 --height 1000 -- --expect-picked "$element" --expect-solver hierarchical \
    --expect-view scene --expect-view convergence || exit 1
fail() { echo "FAILED: $*"; jq '.pipelines[0] | {picked, picked_surface, shown_elements, links}' "$out/shot.json"; exit 1; }
json=$out/shot.json
[ "$(jq -r '.pipelines[0].picked_surface' "$json")" = floor ] || fail "element $element is not on the floor"
[ "$(jq -r '.pipelines[0].converged' "$json")" = true ] || fail "the solve did not converge"
[ "$(jq -r '.pipelines[0].links.answered' "$json")" = true ] || fail "the links panel got no answer"
links=$(jq -r '.pipelines[0].links.links' "$json")
[ "$links" -gt 0 ] || fail "the links panel lists no links"
sum=$(jq -r '[.pipelines[0].links.levels[].links] | add' "$json")
[ "$sum" = "$links" ] || fail "the links per level add up to $sum, not $links"
levels=$(jq -r '.pipelines[0].links.levels | length' "$json")
[ "$(jq -r '.pipelines[0].links.drawn' "$json")" = true ] || fail "the scene view does not draw the links"
# The leaves are the solution: the scene view draws the solver's leaves, not the input polygons.
shown=$(jq -r '.pipelines[0].shown_elements' "$json") input=$(jq -r '.pipelines[0].elements' "$json")
[ "$shown" -gt "$input" ] || fail "the scene view shows $shown elements, the input mesh has $input: not the leaves"
# The links of an element and its ancestors see the scene once: their F add up to at most 1 (the
# method's F errs by about 1%), less by what leaves through the box's open front (leaf 450 is at
# the front edge of the floor: 0.45).
ff=$(jq -r '.pipelines[0].links.form_factor_sum' "$json")
awk -v f="$ff" 'BEGIN { exit !(f > 0.3 && f < 1.02) }' || fail "the links' form factors add up to $ff, not within (0.3, 1.02)"
echo "links view: element $element on the floor, $links links over $levels levels, sum F = $ff, $shown leaves drawn"
