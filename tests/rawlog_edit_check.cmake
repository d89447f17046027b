# Writes rawlogs with amm-simulate (beacon ranges; side-scan blocks) and checks
# that stock `rawlog-edit --info`, with the one library the README names for -p
# (libamm_sonar.so, which loads every rawlog class of the project), reads every
# object of both.
set(out ${BIN}/test_out/rawlog_edit_check)
file(REMOVE_RECURSE ${out})
execute_process(COMMAND ${BIN}/bin/amm-simulate ${SRC}/ini/thesis.ini --out ${out} --set simulation.steps=80
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "amm-simulate failed: ${rc}")
endif()
execute_process(COMMAND ${RAWLOG_EDIT} --info -i ${out}/simulation.rawlog -p ${BIN}/lib/libamm_sonar.so
                OUTPUT_VARIABLE info ERROR_VARIABLE err RESULT_VARIABLE rc)
message(STATUS "${info}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "rawlog-edit failed (${rc}): ${err}")
endif()
# 80 steps = 80 action collections + 80 sensory frames; both must be reported.
string(REGEX MATCH "Overall number of objects *: *160" all "${info}")
string(REGEX MATCH "BEACON_RANGES */ *80 " frames "${info}")
if(NOT all OR NOT frames)
  message(FATAL_ERROR "rawlog-edit did not read all 160 objects:\n${info}\n${err}")
endif()

set(sonar ${BIN}/test_out/rawlog_edit_check_sonar)
file(REMOVE_RECURSE ${sonar})
execute_process(COMMAND ${BIN}/bin/amm-simulate ${SRC}/ini/sonar_circle.ini --out ${sonar} --set simulation.steps=6
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "amm-simulate (sonar) failed: ${rc}")
endif()
execute_process(COMMAND ${RAWLOG_EDIT} --info -i ${sonar}/simulation.rawlog -p ${BIN}/lib/libamm_sonar.so
                OUTPUT_VARIABLE info ERROR_VARIABLE err RESULT_VARIABLE rc)
string(REGEX MATCH "Overall number of objects *: *12" all "${info}")
string(REGEX MATCH "SIDESCAN */ *6 " frames "${info}")
if(NOT rc EQUAL 0 OR NOT all OR NOT frames)
  message(FATAL_ERROR "rawlog-edit did not read the sonar rawlog (${rc}):\n${info}\n${err}")
endif()
