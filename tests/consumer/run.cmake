# The consumer test: install the build tree into a fresh prefix, run the installed `smctune tune`
# with a small budget, build tests/consumer against the prefix with find_package(smctune), and run
# it (it tunes the same config through the C++ API and compares with the CLI's gains.json, then
# tunes an installed plant file found by name). From an empty folder, the installed `smctune`
# finds its shipped config by name (`smctune tune robot_2dof`) and lists the installed plant files.
# Where the Python module is built, the installed one runs a shipped config by name and by its
# configs/ path from the empty folder too. Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR; PYTHON
# (the interpreter, empty without the module) and PYTHON_DIR (its folder under the prefix).
set(prefix "${WORK_DIR}/prefix")
set(evaluations 12)
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "failed (${code}): ${ARGN}")
  endif()
endfunction()
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
run("${prefix}/bin/smctune" tune "${SOURCE_DIR}/configs/robot_2dof.tune.ini" --quiet --no-report
    --set global.max_evaluations=${evaluations} --set local.max_iterations=2
    --set pareto.enabled=false
    --out "${WORK_DIR}/cli")
# From an empty folder: the shipped config by name, the installed plant files listed.
set(empty "${WORK_DIR}/empty")
file(MAKE_DIRECTORY "${empty}")
execute_process(COMMAND "${prefix}/bin/smctune" tune robot_2dof --quiet --no-report
                --set global.max_evaluations=${evaluations} --set local.max_iterations=2
                --set pareto.enabled=false --set tune.searches=1 --out by_name
                WORKING_DIRECTORY "${empty}" RESULT_VARIABLE code)
if(NOT code EQUAL 0 OR NOT EXISTS "${empty}/by_name/gains.json")
  message(FATAL_ERROR "smctune tune robot_2dof from an empty folder failed (${code})")
endif()
execute_process(COMMAND "${prefix}/bin/smctune" list WORKING_DIRECTORY "${empty}"
                OUTPUT_VARIABLE listed RESULT_VARIABLE code)
string(FIND "${listed}" "${prefix}/share/smctune/problems/duffing.plant.ini" at)
if(NOT code EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "smctune list does not show the installed plant files:\n${listed}")
endif()
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/build"
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
# (The consumer is not installed next to share/smctune: the data folder is given to it.)
run(${CMAKE_COMMAND} -E env "SMCTUNE_DATA_DIR=${prefix}/share/smctune"
    "${WORK_DIR}/build/consumer" "${SOURCE_DIR}" "${WORK_DIR}/cli/gains.json" ${evaluations}
    "${prefix}/share/smctune")
if(PYTHON)
  execute_process(
    COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${prefix}/${PYTHON_DIR}" ${PYTHON} -c
            "import smctune; a = smctune.simulate('robot_2dof_intsmc_tracking'); b = smctune.simulate('configs/robot_2dof_intsmc_tracking.ini'); assert a.ok and a.metrics == b.metrics, a.message; assert smctune.__file__.startswith('${prefix}'), smctune.__file__; assert smctune.load_run('robot_2dof_intsmc_tracking').source.startswith('${prefix}/share/smctune/'); print(a.metrics['rmse']['e_q1'])"
    WORKING_DIRECTORY "${empty}" RESULT_VARIABLE code OUTPUT_VARIABLE printed ERROR_VARIABLE errors)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "the installed Python module failed (${code}):\n${printed}${errors}")
  endif()
endif()
