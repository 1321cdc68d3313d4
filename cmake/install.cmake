# cmake --install and the Debian package (CPack), docs/install.md. Under PREFIX:
#   lib/railcm/                      railcm.so, railcm-read (beside the extension, where
#                                    railcm-ingest looks), railcm-synth and railcm-geometry (the demo)
#   bin/                             railcm-ingest, railcm-report, railcm-notify, railcm-worker,
#                                    railcm-demo
#   share/railcm/sql/                schema.sql, alert_rules.sql, views.sql, migrations/
#   share/railcm/fixtures/           the demo's crossings, schedule and scripts
#   lib/python3/dist-packages/railcm the Python package (Debian's place for it under /usr)
#   share/doc/railcm/                README.md, CHANGELOG.md, LICENSE, docs/
# The scripts find the package, the extension and the SQL files from their own place (bin/ under
# PREFIX, or a checkout's scripts/), so an installed tree needs no environment variable.
set(RAILCM_LIBEXEC lib/railcm)
set(RAILCM_DATA share/railcm)
set(RAILCM_PYTHON_DIR lib/python3/dist-packages)

install(TARGETS railcm LIBRARY DESTINATION ${RAILCM_LIBEXEC})
install(TARGETS railcm-read RUNTIME DESTINATION ${RAILCM_LIBEXEC})
foreach(tool railcm-synth railcm-geometry)
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${RAILCM_LIBEXEC})
  endif()
endforeach()
install(PROGRAMS scripts/railcm-ingest scripts/railcm-report scripts/railcm-notify scripts/railcm-worker
                 scripts/railcm-demo DESTINATION bin)
install(FILES sql/schema.sql sql/alert_rules.sql sql/views.sql DESTINATION ${RAILCM_DATA}/sql)
install(DIRECTORY sql/migrations DESTINATION ${RAILCM_DATA}/sql FILES_MATCHING PATTERN "*.sql")
install(FILES fixtures/crossings.csv DESTINATION ${RAILCM_DATA}/fixtures)
install(PROGRAMS fixtures/make-demo-db DESTINATION ${RAILCM_DATA}/fixtures)
install(FILES fixtures/synth/crossing_condition.csv fixtures/synth/demo_schedule.csv
        DESTINATION ${RAILCM_DATA}/fixtures/synth)
install(PROGRAMS fixtures/geometry/load-geometry DESTINATION ${RAILCM_DATA}/fixtures/geometry)
install(FILES python/railcm/__init__.py DESTINATION ${RAILCM_PYTHON_DIR}/railcm)
install(FILES README.md CHANGELOG.md LICENSE DESTINATION share/doc/railcm)
install(DIRECTORY docs/ DESTINATION share/doc/railcm/docs)

# The Debian package: cpack -G DEB in the build folder (railcm_<version>_<arch>.deb). The
# libraries' packages come from dpkg-shlibdeps over the ELF files (libsqlite3-0, libfftw3,
# libcholmod, libhdf5, libsndfile, the C++ runtime); the rest is what the scripts run.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME railcm)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR railcm)
set(CPACK_PACKAGE_CONTACT "railcm maintainers <railcm@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "condition monitoring of railway crossings inside SQLite")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "A loadable SQLite extension that computes, from sleeper-accelerometer\n"
       "recordings, the train speed, saturation, the reconstructed sleeper\n"
       "displacement and the crossing condition indicator, with a vertical\n"
       "vehicle-track simulator; the monitoring database's schema, the ingest,\n"
       "report, notification and worker scripts, a demo and a Python package.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# sqlite3: the shell that railcm-demo and make-demo-db run; python3-numpy: railcm.recording().
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3 (>= 3.9), python3-numpy, sqlite3")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/cmake/deb/prerm)
include(CPack)
