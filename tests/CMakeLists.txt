include(GoogleTest)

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
      gtest_discover_tests(railcm_${module}_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${module})
    endif()
  endif()
endforeach()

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
  add_test(NAME py.${name} COMMAND ${RAILCM_PYTHON} -m unittest -v ${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ext)
  set_tests_properties(py.${name} PROPERTIES ENVIRONMENT "${sql_env}" LABELS "python" TIMEOUT 900)
  if(name STREQUAL "test_demo")  # three full demo databases: minutes on a loaded machine
    set_tests_properties(py.${name} PROPERTIES TIMEOUT 2400)
  endif()
endforeach()
