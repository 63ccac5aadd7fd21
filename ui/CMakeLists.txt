# needlesteer_ui: Qt 6 widgets of the console (3D views, plots, panels). Presents, never decides.
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets)
set(CMAKE_AUTOMOC ON)
file(GLOB_RECURSE UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
add_library(needlesteer_ui STATIC ${UI_SOURCES})
target_link_libraries(needlesteer_ui PUBLIC needlesteer_hardware Qt6::Widgets PRIVATE needlesteer_warnings)
