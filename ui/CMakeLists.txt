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
  FiltersSources FiltersCore
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation RenderingUI
  InteractionStyle InteractionWidgets IOGeometry IOImage)
# The report's offscreen snapshot checks the X display (and its GLX) before VTK would abort.
find_package(X11 REQUIRED)
set(CMAKE_AUTOMOC ON)
# Not recursive: ui/report/ is its own target.
file(GLOB UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
add_library(needlesteer_ui STATIC ${UI_SOURCES})
target_link_libraries(needlesteer_ui
  PUBLIC needlesteer_hardware needlesteer_report Qt6::Widgets Qt6::Gui ${VTK_LIBRARIES}
  PRIVATE needlesteer_warnings X11::X11)
# Without this the object factories (render window, text renderer) come back null.
vtk_module_autoinit(TARGETS needlesteer_ui MODULES ${VTK_LIBRARIES})
