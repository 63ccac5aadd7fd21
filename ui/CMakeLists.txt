# needlesteer_ui: Qt 6 widgets of the console (3D views, plots, panels). Presents, never decides.
# VTK is hosted in a Qt 6 QOpenGLWidget (ui/vtk_view): Debian's VTK Qt module is built against
# Qt 5, so GUISupportQt is never asked for (design/QT_VTK.md).
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets OpenGLWidgets OpenGL Charts)
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonColor
  FiltersSources FiltersCore
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation RenderingUI
  InteractionStyle InteractionWidgets IOGeometry IOImage)
# The report's offscreen snapshot checks the X display (and its GLX) before VTK would abort.
find_package(X11 REQUIRED)
set(CMAKE_AUTOMOC ON)
file(GLOB_RECURSE UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
add_library(needlesteer_ui STATIC ${UI_SOURCES})
target_link_libraries(needlesteer_ui
  PUBLIC needlesteer_hardware Qt6::Widgets Qt6::OpenGLWidgets Qt6::OpenGL Qt6::Charts ${VTK_LIBRARIES}
  PRIVATE needlesteer_warnings X11::X11)
needlesteer_layer(needlesteer_ui LAYER ui)
# Without this the object factories (render window, text renderer) come back null.
vtk_module_autoinit(TARGETS needlesteer_ui MODULES ${VTK_LIBRARIES})
