# needlesteer_console_window: the console's window composed with the app layer (app -> ui): the
# runtime that wires a ConsoleStack to the window and its docks, the engineer's access and
# calibration panel, the replay of a session file with its transport bar and event panel, and
# needlesteer-console's application object (Live / Replay / Demo, the scripted operator, the FPS
# harness).
set(CMAKE_AUTOMOC ON)
add_library(needlesteer_console_window STATIC
  calibration_panel.cpp calibration_panel.hpp
  console_application.cpp console_application.hpp
  console_geometry.cpp console_geometry.hpp
  console_runtime.cpp console_runtime.hpp
  console_window.cpp console_window.hpp
  engineer_access.cpp engineer_access.hpp
  fiducial_registration.cpp fiducial_registration.hpp
  fps_measurement.cpp fps_measurement.hpp
  image_guidance.cpp image_guidance.hpp
  replay_bar.cpp replay_bar.hpp
  replay_controller.cpp replay_controller.hpp
  replay_panel.cpp replay_panel.hpp
  scripted_operator.cpp scripted_operator.hpp)
target_link_libraries(needlesteer_console_window PUBLIC needlesteer_app needlesteer_ui PRIVATE needlesteer_scenario needlesteer_warnings)
needlesteer_layer(needlesteer_console_window LAYER app)
