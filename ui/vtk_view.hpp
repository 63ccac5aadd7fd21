#pragma once
// A QOpenGLWidget that hosts a vtkGenericOpenGLRenderWindow (design/QT_VTK.md): Debian's VTK Qt
// module is built against Qt 5, so this is the Qt 6 equivalent of QVTKOpenGLNativeWidget.
// VTK renders into its own framebuffer inside paintGL; the result is blitted into the widget's
// framebuffer. Mouse and wheel events drive a trackball camera. Needs a real GL context
// (xcb, or Xvfb in tests), not the offscreen platform.
#include <QImage>
#include <QOpenGLWidget>
#include <vtkSmartPointer.h>

class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkObject;

namespace ns::ui {

class VtkView : public QOpenGLWidget {
    Q_OBJECT
public:
    explicit VtkView(QWidget* parent = nullptr);
    ~VtkView() override;

    vtkGenericOpenGLRenderWindow* renderWindow() const;
    vtkGenericRenderWindowInteractor* interactor() const;
    /// Adds a renderer (a scene) to the window; the view keeps a reference.
    void addRenderer(vtkRenderer* renderer);

    /// Renders now and returns the widget's pixels (device pixels), e.g. for tests and screenshots.
    QImage grabImage();
    /// Frames painted so far (each paintGL that rendered and blitted).
    std::uint64_t frameCount() const { return frames_; }
    /// Total time spent in paintGL (VTK render and blit), s.
    double paintSeconds() const { return paintSeconds_; }
    /// True once a GL context was initialised and VTK accepted it.
    bool isReady() const { return ready_; }

protected:
    void initializeGL() override;
    void resizeGL(int w, int h) override;
    void paintGL() override;

    void mousePressEvent(QMouseEvent* event) override;
    void mouseReleaseEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void mouseDoubleClickEvent(QMouseEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void enterEvent(QEnterEvent* event) override;
    void leaveEvent(QEvent* event) override;

private slots:
    void onContextAboutToBeDestroyed();

private:
    void onWindowEvent(vtkObject* caller, unsigned long eventId, void* callData);
    void onInteractorRender(vtkObject* caller, unsigned long eventId, void* callData);
    void releaseContext();
    void setEventPosition(const QPointF& pos, Qt::KeyboardModifiers modifiers);

    vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
    vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
    bool ready_ = false;
    bool inPaint_ = false;
    std::uint64_t frames_ = 0;
    double paintSeconds_ = 0;
};

} // namespace ns::ui
