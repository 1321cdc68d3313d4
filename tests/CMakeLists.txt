include(GoogleTest)

# ctest -j starts the tests of highest COST first. A clean build has no
# Testing/Temporary/CTestCostData.txt (ctest's own record of past durations) yet, so without these
# hints the long tests, declared last, would start last and run alone at the end. Rough seconds
# on the 2-core machine under load (2025-12-13): only the order matters.
set(RAILCM_TEST_COST_sim 30)          # under ASan: Convergence 85 s, Plausibility 47 s, ...
set(RAILCM_TEST_COST_py.test_demo 150)  # per seed, Release only (skipped under ASan)
set(RAILCM_TEST_COST_py.test_calibration 95)
set(RAILCM_TEST_COST_py.test_report 80)
set(RAILCM_TEST_COST_py.test_refresh 60)
set(RAILCM_TEST_COST_py.test_reference 35)
set(RAILCM_TEST_COST_py.test_retention 30)  # SIGKILLs during retention, compression and archiving
set(RAILCM_TEST_COST_py.test_jobs_reliability 20)
set(RAILCM_TEST_COST_py.test_geo 20)
set(RAILCM_TEST_COST_py.test_geo_fuzz 20)
set(RAILCM_TEST_COST_py.test_mbs_fuzz 30)  # under ASan
set(RAILCM_TEST_COST_py.test_indicator_correlation 70)  # Release only (skipped under ASan)
set(RAILCM_TEST_COST_py.test_grafana 30)  # a demo database; Release only (skipped under ASan)

# One GoogleTest binary per core module: tests/core/<module>/*.cpp -> railcm_<module>_tests.
file(GLOB module_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/core/*)
foreach(dir ${module_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(module ${dir} NAME)
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(sources AND TARGET railcm_${module})
      add_executable(railcm_${module}_tests ${sources})
      target_link_libraries(railcm_${module}_tests PRIVATE railcm_${module} GTest::gtest_main)
      if(TARGET railcm_synth)
        target_link_libraries(railcm_${module}_tests PRIVATE railcm_synth)
      endif()
      # One label: a ';' list here is flattened into property/value pairs by gtest_discover_tests.
      # COST: see RAILCM_TEST_COST below (the simulator's tests are the long ones under ASan).
      set(cost 0)
      if(DEFINED RAILCM_TEST_COST_${module})
        set(cost ${RAILCM_TEST_COST_${module}})
      endif()
      gtest_discover_tests(railcm_${module}_tests DISCOVERY_TIMEOUT 120
                           PROPERTIES LABELS ${module} COST ${cost})
    endif()
  endif()
endforeach()

# The HDF5 writer of tests/ext/test_readers.py (the files it writes hold values the test chose).
add_executable(railcm-test-hdf5 readers/write_hdf5_main.cpp)
target_link_libraries(railcm-test-hdf5 PRIVATE PkgConfig::HDF5)
set_target_properties(railcm-test-hdf5 PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# SQL-level tests: every tests/ext/*.sql prints only lines equal to 1; tests/ext/test_*.py use
# Debian's python3 with numpy and SciPy as oracles. Both load the built railcm.so.
set(RAILCM_PYTHON /usr/bin/python3)
set(sql_env "RAILCM_EXT=$<TARGET_FILE:railcm>" "RAILCM_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
            "RAILCM_BUILD_DIR=${PROJECT_BINARY_DIR}")
if(RAILCM_SANITIZE)
  # The sqlite3 shell and python3 are not instrumented: the sanitizer runtime must come first.
  # python3 does not link libstdc++, and ASan must see it at start-up to intercept C++ throws.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE cxx_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND sql_env "LD_PRELOAD=${asan_runtime}:${cxx_runtime}"
       "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1"
       "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
endif()

file(GLOB sql_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ext/*.sql)
foreach(script ${sql_tests})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME sql.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_sql_test.sh ${script})
  set_tests_properties(sql.${name} PROPERTIES ENVIRONMENT "${sql_env}" LABELS "sql")
endforeach()

file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ext/test_*.py)
foreach(script ${py_tests})
  get_filename_component(name ${script} NAME_WE)
  set(cost 0)
  if(DEFINED RAILCM_TEST_COST_py.${name})
    set(cost ${RAILCM_TEST_COST_py.${name}})
  endif()
  if(name STREQUAL "test_demo")
    # Three full demo databases, one test per seed (RAILCM_DEMO_SEEDS) so that ctest -j runs
    # them beside the others instead of one test of minutes that alone sets the run's length.
    foreach(seed 1 2 3)
      add_test(NAME py.${name}.seed${seed} COMMAND ${RAILCM_PYTHON} -m unittest -v ${name}
               WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ext)
      set_tests_properties(py.${name}.seed${seed} PROPERTIES
                           ENVIRONMENT "${sql_env};RAILCM_DEMO_SEEDS=${seed}" LABELS "python"
                           TIMEOUT 1200 COST ${cost})
    endforeach()
    continue()
  endif()
  add_test(NAME py.${name} COMMAND ${RAILCM_PYTHON} -m unittest -v ${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ext)
  set_tests_properties(py.${name} PROPERTIES ENVIRONMENT "${sql_env}" LABELS "python" TIMEOUT 900
                       COST ${cost})
endforeach()

# tests/install: cmake --install into a temporary prefix with the demo run from there, and the
# Debian package (cpack, dpkg-deb, dpkg -i, dpkg -P): on the Release build only, not under the
# sanitizers (they test the install, not the code, and the package is built from Release).
if(NOT RAILCM_SANITIZE)
  file(GLOB install_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/install/test_*.py)
  foreach(script ${install_tests})
    get_filename_component(name ${script} NAME_WE)
    string(REPLACE "test_" "" short ${name})
    add_test(NAME install.${short} COMMAND ${RAILCM_PYTHON} -m unittest -v ${name}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/install)
    set_tests_properties(install.${short} PROPERTIES ENVIRONMENT "${sql_env}" LABELS "install" TIMEOUT 900
                         COST 60)
  endforeach()
endif()
