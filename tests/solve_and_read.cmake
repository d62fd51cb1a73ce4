# The issue's "done when": solve the empty Cornell box with uniform:max_edge=0.05, exact
# form factors and Southwell, then read solution.vtp and the whole snapshot series in VTK.
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${RADIOSITY} solve ${SOURCE_DIR}/scenes/cornell_box_empty/cornell_box_empty.json
                        --mesher uniform:max_edge=0.05 --form-factors exact --solver southwell:tolerance=1e-4
                        --out ${OUT} --quiet --snapshots --write-form-factors
                RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "radiosity solve failed: ${status}")
endif()
foreach(file elements.csv convergence.csv form_factors.mtx solution.vtp snapshots.pvd run.json)
  if(NOT EXISTS ${OUT}/${file})
    message(FATAL_ERROR "missing ${file}")
  endif()
endforeach()
foreach(file solution.vtp snapshots.pvd)
  execute_process(COMMAND ${VTP_CHECK} ${OUT}/${file} RESULT_VARIABLE status OUTPUT_VARIABLE text)
  message(STATUS "${text}")
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "VTK could not read ${file}")
  endif()
  if(NOT text MATCHES "cell:radiosity/" OR NOT text MATCHES "point:radiosity_smooth/")
    message(FATAL_ERROR "arrays missing in ${file}")
  endif()
endforeach()
