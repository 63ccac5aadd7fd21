# needlesteer_report (ui/report/): the PDF report on Qt Gui only; always built (the CLI links it).
add_subdirectory(report)
if(NOT NEEDLESTEER_BUILD_UI)
  return()
endif()

# needlesteer_ui: Qt 6 widgets of the console (3D views, plots, panels). Presents, never decides.
# VTK renders with a Qt 6 QOpenGLContext (ui/vtk_view; Qt Gui): Debian's VTK Qt module is built
# against Qt 5, so GUISupportQt is never asked for (design/QT_VTK.md). No Qt Charts, Qt OpenGL or
# OpenGLWidgets: nothing here uses them.
find_package(Qt6 6.4 REQUIRED COMPONENTS Gui Widgets)
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonColor
  FiltersSources FiltersCore ImagingCore
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation RenderingUI
  InteractionStyle InteractionWidgets IOGeometry IOImage)
# The report's offscreen snapshot checks the X display (and its GLX) before VTK would abort.
find_package(X11 REQUIRED)
set(CMAKE_AUTOMOC ON)
# Explicit source list (a new file is added here); ui/report/ is its own target. The headers
# with no .cpp (guidance_view.hpp, view_state.hpp, slice_view_state.hpp, plan_review_state.hpp) are plain structs;
# view_change.hpp is inline comparisons of them.
add_library(needlesteer_ui STATIC
  accessible_label.cpp
  demo_scenario.cpp
  diagnostics_panel.cpp
  engineer_pin.cpp
  force_plot.cpp
  frame_monitor_model.cpp
  image_views_panel.cpp
  live_text.cpp
  main_window.cpp
  master_scene.cpp
  min_max_series.cpp
  phantom_geometry.cpp
  plan_review_panel.cpp
  procedure_panel.cpp
  replay_events.cpp
  report_snapshot.cpp
  scene_geometry.cpp
  slave_scene.cpp
  slice_geometry.cpp
  slice_view.cpp
  status_panel.cpp
  surface_format.cpp
  table_columns.cpp
  targeting_view.cpp
  virtual_master_dock.cpp
  volume_outline.cpp
  vtk_view.cpp)
target_link_libraries(needlesteer_ui
  PUBLIC needlesteer_hardware needlesteer_report Qt6::Widgets Qt6::Gui ${VTK_LIBRARIES}
  PRIVATE needlesteer_warnings X11::X11)
needlesteer_layer(needlesteer_ui LAYER ui)
# Without this the object factories (render window, text renderer) come back null.
vtk_module_autoinit(TARGETS needlesteer_ui MODULES ${VTK_LIBRARIES})
