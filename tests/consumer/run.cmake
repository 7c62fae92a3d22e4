# The consumer test: install the build tree into a fresh prefix, run the installed `smctune tune`
# with a small budget, build tests/consumer against the prefix with find_package(smctune), and run
# it (it tunes the same config through the C++ API and compares with the CLI's gains.json).
# Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR.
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
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/build"
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer" "${SOURCE_DIR}" "${WORK_DIR}/cli/gains.json" ${evaluations})
