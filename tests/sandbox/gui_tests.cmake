# The sandbox's gui tests (ctest -L gui): each runs radiosity-sandbox headless under Xvfb
# in scripted mode on a coarse Cornell box (uniform:max_edge=0.1, 344 elements) and checks
# the screenshot it writes with sandbox-screenshot-check (sandbox/tools/). Included from
# sandbox/CMakeLists.txt.
set(RAD_GUI_RUN ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_case.sh)
set(RAD_GUI_OUT ${PROJECT_BINARY_DIR}/gui-tests)
set(RAD_GUI_COARSE --mesher uniform:max_edge=0.1)

# Starts on the Cornell box (no scene given), solves, every view is rendered; the walls'
# colours and the blocks' shadows on screen agree with the exported radiosity.
add_test(NAME gui_cornell_box_views
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/cornell_box_views ${RAD_GUI_COARSE} --form-factors hemicube:resolution=64
          --solver gauss_seidel --pick 40 --frames 3
          -- --elements @OUT@/export/elements.csv --expect-picked 40 --expect-pipelines 1
          --expect-view scene --expect-view form_factor_scene --expect-view form_factor_matrix
          --expect-view hemicube --expect-view convergence)

# The scene is shown before its analysis ends (issue 28): the first frame with the mesh is
# written (--first-scene-screenshot) and comes within a few seconds of the start (Lucy's box
# is measured by bench_real_scenes --only first-frame: 2 s).
add_test(NAME gui_first_scene_frame
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/first_scene_frame ${RAD_GUI_COARSE} --solver stochastic_jacobi
          --first-scene-screenshot ${RAD_GUI_OUT}/first_scene_frame/first.png --frames 1
          -- --expect-scene-shown-within 10 --expect-view scene)

# Picking from the script, then switching the solver: the form factors are reused
# (built once) and the second solve is the one shown.
add_test(NAME gui_pick_and_switch_solver
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/pick_and_switch ${RAD_GUI_COARSE} --form-factors exact --solver jacobi:tolerance=1e-4
          --switch-solver southwell:tolerance=1e-4 --pick 10 --frames 2 --width 1280 --height 800
          -- --expect-picked 10 --expect-solver southwell --expect-solves 2
          --expect-form-factor-generation 1 --expect-view scene --expect-view convergence)

# Switching the form-factor kernel from the script rebuilds the matrix (and keeps the mesh).
add_test(NAME gui_switch_form_factors
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/switch_form_factors ${RAD_GUI_COARSE} --form-factors exact --solver gauss_seidel
          --switch-form-factors hemicube:resolution=32 --pick 5 --frames 2 --font-scale 1.5
          -- --expect-solves 2 --expect-form-factor-generation 2 --expect-view form_factor_matrix)

# Compare mode from the command line: two pipelines side by side, both stopped at 100.
add_test(NAME gui_preset_compare
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/preset_compare ${RAD_GUI_COARSE} --form-factors hemicube:resolution=64
          --solver gauss_seidel:step=row --compare --compare-solver southwell --stop-at 1,2,24,100 --frames 2
          -- --expect-compare --expect-pipelines 2 --expect-iteration 100
          --expect-view scene --expect-view scene_b --expect-view convergence)

# The lecture preset opens compare mode in the figure layout: 2 x 4 tiles (Gauss-Seidel
# one row at a time above Southwell, at 1, 2, 24, 100), each rendered, not black, at its
# iteration; Southwell's first tile is the brighter; the export holds figure.png.
add_test(NAME gui_lecture_figure
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/lecture_figure
          --preset ${PROJECT_SOURCE_DIR}/sandbox/presets/lecture_figure_gs_vs_progressive.json
          ${RAD_GUI_COARSE} --frames 2
          -- --expect-compare --expect-pipelines 2 --expect-iteration 100 --expect-figure-tiles 8
          --expect-view figure_A_1 --expect-view figure_B_100 --expect-view convergence
          --expect-figure-png @OUT@/export/figure.png)

# No display: one clear line and a non-zero exit, no crash.
add_test(NAME gui_no_display
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox>)
set_tests_properties(gui_no_display PROPERTIES WILL_FAIL TRUE)
add_test(NAME gui_no_display_message
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox>)
set_tests_properties(gui_no_display_message PROPERTIES PASS_REGULAR_EXPRESSION "no display.*xvfb-run -a")

# Bad input: exit 2 with one line naming the file.
add_test(NAME gui_bad_preset
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox>
          --preset ${PROJECT_SOURCE_DIR}/tests/sandbox/bad_preset.json)
set_tests_properties(gui_bad_preset PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_preset.json: unknown key 'pipline'")
add_test(NAME gui_bad_preset_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 $<TARGET_FILE:radiosity-sandbox>
          --preset ${PROJECT_SOURCE_DIR}/tests/sandbox/bad_preset.json)
add_test(NAME gui_bad_scene_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 $<TARGET_FILE:radiosity-sandbox>
          /nonexistent/scene.json)

set_tests_properties(gui_cornell_box_views gui_first_scene_frame gui_pick_and_switch_solver gui_switch_form_factors
  gui_preset_compare gui_lecture_figure gui_no_display gui_no_display_message gui_bad_preset gui_bad_preset_status
  gui_bad_scene_status
  PROPERTIES LABELS gui TIMEOUT 300)

# The true error: on the empty Cornell box with a reference and a study the test makes itself,
# the convergence chart draws the error curves, the scene view is coloured by the error per
# element, the state JSON has the error numbers, and the study plot draws its runs
# (tests/sandbox/accuracy_check.cpp checks the pixels of the accuracy features); a click on a
# run of the study (real mouse input) loads its configuration into pipeline A and solves it.
add_executable(sandbox-accuracy-check ${PROJECT_SOURCE_DIR}/tests/sandbox/accuracy_check.cpp)
target_include_directories(sandbox-accuracy-check PRIVATE /usr/include/stb)
target_link_libraries(sandbox-accuracy-check PRIVATE nlohmann_json::nlohmann_json stb)
add_test(NAME gui_true_error_and_study
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_accuracy.sh $<TARGET_FILE:radiosity>
          $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          $<TARGET_FILE:sandbox-accuracy-check> $<TARGET_FILE:sandbox-x-input> ${PROJECT_SOURCE_DIR}
          ${RAD_GUI_OUT}/true_error)
set_tests_properties(gui_true_error_and_study PROPERTIES LABELS gui TIMEOUT 120)
# Bad accuracy input is the user's to fix (exit 2, one line), checked before any window.
add_test(NAME gui_show_error_without_reference
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --show-error
          --reference /nonexistent/reference.json)
add_test(NAME gui_bad_study
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --study /nonexistent/study)
add_test(NAME gui_bad_colouring
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --colour nonsense)
set_tests_properties(gui_show_error_without_reference PROPERTIES
  PASS_REGULAR_EXPRESSION "--show-error: no true error: /nonexistent/reference.json: no such file")
set_tests_properties(gui_bad_study PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/study: no study here")
set_tests_properties(gui_bad_colouring PROPERTIES PASS_REGULAR_EXPRESSION "--colouring nonsense: unknown; valid:")
add_test(NAME gui_bad_study_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 ${CMAKE_COMMAND} -E env --unset=DISPLAY
          $<TARGET_FILE:radiosity-sandbox> --study /nonexistent/study)
set_tests_properties(gui_show_error_without_reference gui_bad_study gui_bad_colouring gui_bad_study_status
  PROPERTIES LABELS gui TIMEOUT 60)

# Real mouse input through the X server (sandbox/tools/x_input.cpp): a click on an element
# picks it, a drag orbits the camera and is not a click.
add_test(NAME gui_mouse_pick_and_orbit
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_mouse.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> $<TARGET_FILE:sandbox-x-input> ${RAD_GUI_OUT}/mouse)
set_tests_properties(gui_mouse_pick_and_orbit PROPERTIES LABELS gui TIMEOUT 600)

# A mesh that changes during the run (issue 12): the adaptive mesher refines twice while the
# solve runs; the scrubber goes back before the first refinement (the scene view draws the
# coarse mesh of that snapshot) and forward again (the newest mesh), the views never black.
add_test(NAME gui_adaptive_scrub_across_refinement
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_adaptive.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${PROJECT_SOURCE_DIR} ${RAD_GUI_OUT}/adaptive)
set_tests_properties(gui_adaptive_scrub_across_refinement PROPERTIES LABELS gui TIMEOUT 300)

# The final-gather view (issue 12, point 4): the coarse solution (max_edge 0.2, 90 elements)
# final-gathered by rays on the view's worker thread, every level rendered, not black.
add_test(NAME gui_final_gather_view
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/final_gather --mesher uniform:max_edge=0.2 --form-factors hemicube:resolution=32
          --solver gauss_seidel --final-gather --frames 2
          -- --expect-pipelines 1 --expect-view scene --expect-view final_gather --expect-view convergence)
set_tests_properties(gui_final_gather_view PROPERTIES LABELS gui TIMEOUT 300)

# Live edits after convergence (issue 11, point 5; edit_panel.h): --then-edit repaints the back
# wall yellow and brightens the light; Southwell goes on from the converged solve (stderr says
# "incremental" and the reconvergence time beside the cold solve's), the export is taken after
# the edits, and the screen agrees with it (walls, shadows, luminance against B).
add_test(NAME gui_live_edit
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/live_edit ${RAD_GUI_COARSE} --form-factors hemicube:resolution=64
          --solver southwell:tolerance=1e-5 --then-edit back_wall:reflectance=0.75,0.65,0.15
          --then-edit light:emission=80,56,19 --frames 3
          -- --elements @OUT@/export/elements.csv --expect-solves 1 --expect-solver southwell
          --expect-view scene --expect-view convergence)
# The same during a run: the solve pauses at shot 200 (--stop-at), the light turns green, and the
# same solve goes on to the tolerance from there.
add_test(NAME gui_live_edit_during_run
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/live_edit_during_run ${RAD_GUI_COARSE} --form-factors hemicube:resolution=64
          --solver southwell:tolerance=1e-5 --stop-at 200 --then-edit light:emission=30,60,30 --frames 3
          -- --elements @OUT@/export/elements.csv --expect-solves 1 --expect-view scene)
set_tests_properties(gui_live_edit gui_live_edit_during_run PROPERTIES LABELS gui TIMEOUT 300)
# A --then-edit of a surface the scene does not have is the user's to fix: exit 2, one line listing the surfaces.
add_test(NAME gui_bad_then_edit
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --then-edit roof:emission=1,1,1 --frames 1)
add_test(NAME gui_bad_then_edit_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 ${CMAKE_COMMAND} -E env --unset=DISPLAY
          $<TARGET_FILE:radiosity-sandbox> --then-edit light:emission=1,1 --frames 1)
set_tests_properties(gui_bad_then_edit PROPERTIES PASS_REGULAR_EXPRESSION "no surface 'roof'.*its surfaces: floor")
set_tests_properties(gui_bad_then_edit gui_bad_then_edit_status PROPERTIES LABELS gui TIMEOUT 60)

# The lessons in the sandbox (lesson_panel.h): every lesson of lessons/ opens under Xvfb with
# its narration panel (every second one in Czech), and a few cheap ones are walked step by step
# with --lesson-step (each step shown, applied to pipeline A and measured); the state JSON says
# which narration was drawn at each step, which numbers arrived and whether the claim was
# checked; the panel and the view pointed at are rendered. RAD_GUI_LESSONS_FULL=all walks every
# lesson to its end (minutes).
add_test(NAME gui_lessons_walk
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_lessons.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${PROJECT_SOURCE_DIR} ${RAD_GUI_OUT}/lessons)
set_tests_properties(gui_lessons_walk PROPERTIES LABELS gui TIMEOUT 300)
# A lesson step whose "display" names a display kernel (lesson 14's last step: final gathering
# with 32 + 8 rays per pixel) opens the final-gather view rendering that kernel beside the scene.
add_test(NAME gui_lesson_step_display_kernel
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/lesson_display_kernel --lesson ${PROJECT_SOURCE_DIR}/lessons/14_final_gathering
          --lesson-step 3 --frames 3 -- --expect-view scene --expect-view final_gather)
# A lesson step with a chart of measured series (lesson 13's step 2: probe error against N, with
# the fitted slopes) draws it in the sandbox once the step is measured, where it points.
add_test(NAME gui_lesson_step_chart
  COMMAND ${RAD_GUI_RUN} $<TARGET_FILE:radiosity-sandbox> $<TARGET_FILE:sandbox-screenshot-check>
          ${RAD_GUI_OUT}/lesson_chart --lesson ${PROJECT_SOURCE_DIR}/lessons/13_gouraud_display
          --lesson-step 2 --frames 3 -- --expect-view scene --expect-view lesson_chart)
set_tests_properties(gui_lesson_step_display_kernel gui_lesson_step_chart PROPERTIES LABELS gui TIMEOUT 300)
# Closing the sandbox while a lesson's steps are measured cancels the measurement (lesson_panel.h).
add_test(NAME gui_lesson_close_while_measuring
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_lesson_cancel.sh $<TARGET_FILE:radiosity-sandbox>
          ${PROJECT_SOURCE_DIR} ${RAD_GUI_OUT}/lesson_cancel)
set_tests_properties(gui_lesson_close_while_measuring PROPERTIES LABELS gui TIMEOUT 120)
# A lesson that is not there, or a step it does not have, is the user's to fix (exit 2, one line).
add_test(NAME gui_bad_lesson
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --lesson /nonexistent/lesson)
add_test(NAME gui_bad_lesson_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 ${CMAKE_COMMAND} -E env --unset=DISPLAY
          $<TARGET_FILE:radiosity-sandbox> --lesson ${PROJECT_SOURCE_DIR}/lessons/01_furnace --lesson-step 99)
set_tests_properties(gui_bad_lesson PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/lesson")
set_tests_properties(gui_bad_lesson gui_bad_lesson_status PROPERTIES LABELS gui TIMEOUT 60)

# The hierarchical links view (issue 11, point 2; links_panel.h): the Cornell box with --mesher none
# --solver hierarchical, leaf 450 of the solver's (on the floor, at the front) picked; the scene view
# draws the leaves (--edges: the quadtrees' edges) and the element's links coloured by level, the
# links panel lists them per level, their form factors add up to at most 1 (run_gui_links.sh).
add_test(NAME gui_hierarchical_links
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_links.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${RAD_GUI_OUT}/hierarchical_links 450)
# A method that stores no F, as a plug-in (tests/plugins/toy_no_f), run through the sandbox: it
# converges, the views render, no form-factor matrix is made or shown (issue 11's done-when).
add_test(NAME gui_toy_method_no_F
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_plugins.sh toy $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${RAD_GUI_OUT}/toy_method_no_F ${CMAKE_COMMAND})
# A watched plug-in folder (issue 15, points 1 and 5; plugin_watch.h): version 2 of the toy copied
# over version 1 while the sandbox runs is reloaded, and the solve runs again on it, mesh kept.
add_test(NAME gui_plugin_reload
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_plugins.sh reload $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${RAD_GUI_OUT}/plugin_reload ${CMAKE_COMMAND})
# A --plugin-dir that is not a folder is the user's to fix: exit 2, one line naming it.
add_test(NAME gui_bad_plugin_dir
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --plugin-dir /nonexistent/plugins)
set_tests_properties(gui_bad_plugin_dir PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/plugins: --plugin-dir names no folder")
set_tests_properties(gui_hierarchical_links gui_toy_method_no_F gui_plugin_reload gui_bad_plugin_dir
  PROPERTIES LABELS gui TIMEOUT 300)

# A student's solver compared with the reference (issue 15; compare_reference.h): the Jacobi
# exercise built with lines that forget rho, and with its reference lines, each loaded as a plug-in
# and run beside `direct` (--compare-reference) on the Cornell box at max_edge 0.2, the scene views
# coloured by |B_A - B_B|; the difference is large for the wrong kernel (> 0.1 of max B) and tiny
# for the right one (< 1e-3), in the state JSON and in the chart's series; the views are rendered.
add_test(NAME gui_plugin_compare_reference
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/run_gui_compare_reference.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${RAD_GUI_OUT}/plugin_compare_reference ${CMAKE_COMMAND})
# --compare-reference without a plug-in's kernel in pipeline A is the user's to fix: exit 2, one line.
add_test(NAME gui_compare_reference_without_plugin
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY $<TARGET_FILE:radiosity-sandbox> --solver jacobi --compare-reference)
add_test(NAME gui_compare_reference_without_plugin_status
  COMMAND ${PROJECT_SOURCE_DIR}/tests/sandbox/expect_status.sh 2 ${CMAKE_COMMAND} -E env --unset=DISPLAY
          $<TARGET_FILE:radiosity-sandbox> --solver jacobi --compare-reference)
set_tests_properties(gui_compare_reference_without_plugin PROPERTIES
  PASS_REGULAR_EXPRESSION "--compare-reference: pipeline A runs no plug-in's kernel")
set_tests_properties(gui_plugin_compare_reference gui_compare_reference_without_plugin
  gui_compare_reference_without_plugin_status PROPERTIES LABELS gui TIMEOUT 300)

# The Export in compare mode also writes each pipeline's glTF bake and web page (`radiosity
# export`'s, issue 27): both glbs pass the Khronos validator, each page holds its frames.
add_test(NAME gui_export_gltf_and_page_compare
  COMMAND ${PROJECT_SOURCE_DIR}/tests/export/run_gui_export.sh $<TARGET_FILE:radiosity-sandbox>
          $<TARGET_FILE:sandbox-screenshot-check> ${RAD_GUI_OUT}/export_gltf_and_page ${RAD_GUI_COARSE}
          --form-factors hemicube:resolution=64 --solver gauss_seidel:step=row --compare --compare-solver southwell
          --stop-at 1,2,24,100 --frames 2
          -- --expect-compare --expect-pipelines 2 --expect-iteration 100)
set_tests_properties(gui_export_gltf_and_page_compare PROPERTIES LABELS "gui;export")
