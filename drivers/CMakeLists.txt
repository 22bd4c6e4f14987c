# SCIP 2.0 codec: pure (no sockets, no clocks, standard library only), so it can also be
# compiled on its own with clang for the libFuzzer target.
set(REFMAP_SCIP_CODEC_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/scip/encoding.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scip/command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scip/status.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scip/reply_parser.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scip/reply_encoder.cpp
  CACHE INTERNAL "SCIP codec sources")
add_library(refmap_scip_codec STATIC ${REFMAP_SCIP_CODEC_SOURCES})
target_include_directories(refmap_scip_codec PUBLIC ${PROJECT_SOURCE_DIR})
refmap_strict(refmap_scip_codec)

# Drivers that touch wires and files: the Ethernet client, capture files, replay.
add_library(refmap_drivers STATIC
  scip/time_sync.cpp
  scip/client.cpp
  scip/client_link.cpp
  scip/client_replies.cpp
  scip/capture.cpp
  scip/replay_source.cpp)
target_link_libraries(refmap_drivers PUBLIC refmap_scip_codec Boost::headers Threads::Threads
                                            spdlog::spdlog)
refmap_strict(refmap_drivers)

# Dynamixel Protocol 2.0 (the rotating rig's motor, issue 7): the pure packet codec, then the
# serial driver (Boost.Asio serial_port, its own thread, a lock-free readings ring).
add_library(refmap_motor_codec STATIC
  motor/crc.cpp
  motor/protocol.cpp
  motor/packet.cpp)
target_include_directories(refmap_motor_codec PUBLIC ${PROJECT_SOURCE_DIR})
refmap_strict(refmap_motor_codec)

add_library(refmap_motor STATIC
  motor/dynamixel_options.cpp
  motor/dynamixel_motor.cpp)
target_link_libraries(refmap_motor PUBLIC refmap_motor_codec Boost::headers Threads::Threads
                                          spdlog::spdlog)
refmap_strict(refmap_motor)

# UrgBenri .ubh recordings (issue 15): a pure text parser, and its conversion to SCIP replies
# (so a recording replays through the same parser as the sensor).
set(REFMAP_UBH_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/ubh/ubh_parser.cpp
  CACHE INTERNAL "UrgBenri parser sources")
add_library(refmap_ubh STATIC ${REFMAP_UBH_SOURCES} ubh/ubh_to_scip.cpp ubh/ubh_file.cpp)
target_link_libraries(refmap_ubh PUBLIC refmap_drivers)
refmap_strict(refmap_ubh)
