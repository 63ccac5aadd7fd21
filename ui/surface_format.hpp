#pragma once
// The OpenGL surface format the VTK views need (design/QT_VTK.md): OpenGL 3.2 core profile,
// depth and stencil buffers, no multisampling. Call before constructing QApplication.
namespace ns::ui {

/// Sets QSurfaceFormat::setDefaultFormat and Qt::AA_ShareOpenGLContexts (so a view can move
/// between top-level windows, e.g. a floated dock, without losing its GL resources).
void setDefaultSurfaceFormat();

} // namespace ns::ui
