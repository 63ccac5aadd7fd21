# needlesteer_app: the console's application layer on Qt Core only (no widgets, no VTK): the
# stack's composition, session recording, the calibration model, the view-state builders and the
# operator's allowed actions. Builds with NEEDLESTEER_BUILD_UI=OFF (the TSan preset runs its
# threaded tests). It may include ui/'s plain view-state headers (app -> ui), never a widget.
set(CMAKE_AUTOMOC ON)
add_library(needlesteer_app STATIC
  calibration_model.cpp calibration_model.hpp
  console_controller.cpp console_controller.hpp
  console_measurement.cpp console_measurement.hpp
  console_options.cpp console_options.hpp
  console_stack.cpp console_stack.hpp
  guidance.cpp guidance.hpp
  igtl_link.cpp igtl_link.hpp
  operator_text.cpp operator_text.hpp
  plan_review.cpp plan_review.hpp
  session_recording.cpp session_recording.hpp
  view_state_builder.cpp view_state_builder.hpp)
target_link_libraries(needlesteer_app PUBLIC needlesteer_hardware needlesteer_igtl_feed Qt6::Core PRIVATE needlesteer_warnings)
needlesteer_layer(needlesteer_app LAYER app)
