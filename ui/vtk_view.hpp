#pragma once
// A widget that hosts a vtkGenericOpenGLRenderWindow (design/QT_VTK.md): Debian's VTK Qt module is
// built against Qt 5, so this is the Qt 6 stand-in for QVTKOpenGLNativeWidget.
//
// VTK renders with the view's own QOpenGLContext on a QOffscreenSurface (into VTK's framebuffers);
// paintEvent reads the picture back and draws it as an image. The widget itself is a plain raster
// widget: the window is then not composed by OpenGL every frame (with QOpenGLWidget, Qt 6 redraws
// the whole 1280x800 window as textured quads on each repaint, which with software OpenGL cost
// as much as a 3D view), repainting the force plot does not touch the views, and docking or
// floating a view never destroys its context. Mouse and wheel events drive a trackball camera.
// Needs a platform with OpenGL contexts (xcb, or Xvfb in tests); elsewhere it paints a blank area.
#include <QImage>
#include <QWidget>
#include <cstdint>
#include <memory>
#include <vector>
#include <vtkSmartPointer.h>

class QOffscreenSurface;
class QOpenGLContext;
class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkObject;

namespace ns::ui {

class VtkView : public QWidget {
    Q_OBJECT
public:
    explicit VtkView(QWidget* parent = nullptr);
    ~VtkView() override;

    vtkGenericOpenGLRenderWindow* renderWindow() const;
    vtkGenericRenderWindowInteractor* interactor() const;
    /// Adds a renderer (a scene) to the window; the view keeps a reference.
    void addRenderer(vtkRenderer* renderer);

    /// Renders now and returns the view's pixels (device pixels), e.g. for tests and screenshots.
    QImage grabImage();
    /// Frames rendered so far (each VTK render read back into the view's image).
    std::uint64_t frameCount() const { return frames_; }
    /// Total time spent rendering (VTK render and read-back), s.
    double paintSeconds() const { return paintSeconds_; }
    /// True once a GL context was initialised and VTK accepted it.
    bool isReady() const { return ready_; }
    /// The scene changed: render it at the next paint (an inset renderer only if it changed too).
    void requestRender();
    /// An inset (a renderer on a part of the view, drawn over the others; e.g. the slave's
    /// close-up) drawn only when it changed: requestInsetRender() (or a resize, a camera move, the
    /// first frame); the other frames keep its pixels from the last frame it was drawn in. Null:
    /// none. The renderer must be one of the view's and its viewport fixed.
    void setInset(vtkRenderer* inset);
    /// The inset changed too: draw it in the next frame (and render that frame).
    void requestInsetRender();
    /// Frames the inset was drawn in (a frame without it costs no inset).
    std::uint64_t insetFrameCount() const { return insetFrames_; }
    /// Draw on change: paints show the last rendered frame unless requestRender() (or a resize, a
    /// camera move, a new renderer) asked for a new one. Off (the default): every paint renders.
    void setRenderOnRequest(bool on) { renderOnRequest_ = on; }
    bool renderOnRequest() const { return renderOnRequest_; }

signals:
    /// A frame was rendered and read back (after the render, before it is painted on screen).
    void frameRendered();

public:
    QSize sizeHint() const override { return {640, 480}; }

protected:
    void paintEvent(QPaintEvent* event) override;
    void resizeEvent(QResizeEvent* event) override;

    void mousePressEvent(QMouseEvent* event) override;
    void mouseReleaseEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void mouseDoubleClickEvent(QMouseEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void enterEvent(QEnterEvent* event) override;
    void leaveEvent(QEvent* event) override;

private:
    bool ensureContext();
    bool makeCurrent();
    /// VTK renders into its framebuffer (unless a render is pending and nothing changed since);
    /// the result lands in image_. renderOthers: the other changed views are rendered before this
    /// view's read-back (a paint; a grab reads its own frame only). False without a context.
    bool renderFrame(bool renderOthers = false);
    /// renderFrame's halves: the render (queued to the driver, flushed), and reading its pixels
    /// into image_ (waits for the driver). False without a context (or nothing rendered).
    bool renderScene();
    bool readBack();
    /// Renders the other changed, visible views (of any window: their paints are pending in this
    /// pass of the event loop), so that the driver rasterises them while the GUI thread works
    /// (their paints only read back).
    void renderOtherDirtyViews();
    static std::vector<VtkView*>& allViews();
    QSize deviceSize() const;
    void onWindowEvent(vtkObject* caller, unsigned long eventId, void* callData);
    void onInteractorRender(vtkObject* caller, unsigned long eventId, void* callData);
    void setEventPosition(const QPointF& pos, Qt::KeyboardModifiers modifiers);

    vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
    vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
    std::unique_ptr<QOpenGLContext> context_;
    std::unique_ptr<QOffscreenSurface> surface_;
    QImage image_;                    ///< the last rendered frame, device pixels, top row first
    std::vector<std::uint32_t> rows_; ///< glReadPixels' bottom-up rows (kept between frames)
    bool contextFailed_ = false;
    bool ready_ = false;
    bool inRender_ = false;
    bool renderOnRequest_ = false;
    bool dirty_ = true;            ///< the scene changed since the last render
    bool rendered_ = false;        ///< rendered, not read back yet
    QRect keptInset_;              ///< the inset's rectangle that the pending render kept
    vtkRenderer* inset_ = nullptr; ///< drawn on change only (the window keeps a reference)
    bool insetDirty_ = true;
    std::uint64_t insetFrames_ = 0;
    /// The inset's rectangle in the image (device pixels, top row first), for the kept pixels.
    QRect insetRect(const QSize& size) const;
    std::uint64_t frames_ = 0;
    double paintSeconds_ = 0;
};

} // namespace ns::ui
