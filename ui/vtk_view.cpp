#include "ui/vtk_view.hpp"

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QWheelEvent>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>

namespace ns::ui {

VtkView::VtkView(QWidget* parent) : QOpenGLWidget(parent)
{
    window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    // Nothing may render before initializeGL hands VTK a context.
    window_->SetReadyForRendering(false);
    // We blit ourselves into the widget's framebuffer at the end of paintGL.
    window_->SetFrameBlitModeToNoBlit();
    window_->SetForceMaximumHardwareLineWidth(1);
    window_->SetMultiSamples(0);
    window_->AddObserver(vtkCommand::WindowMakeCurrentEvent, this, &VtkView::onWindowEvent);
    window_->AddObserver(vtkCommand::WindowIsCurrentEvent, this, &VtkView::onWindowEvent);
    window_->AddObserver(vtkCommand::WindowFrameEvent, this, &VtkView::onWindowEvent);

    interactor_ = vtkSmartPointer<vtkGenericRenderWindowInteractor>::New();
    interactor_->SetRenderWindow(window_);
    auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
    interactor_->SetInteractorStyle(style);
    // The interactor asks for renders (camera moves); we turn them into Qt repaints so that VTK
    // only ever renders inside paintGL, with Qt's context current.
    interactor_->EnableRenderOff();
    interactor_->AddObserver(vtkCommand::RenderEvent, this, &VtkView::onInteractorRender);
    interactor_->Initialize();

    setMouseTracking(true);
    setFocusPolicy(Qt::StrongFocus);
    setMinimumSize(160, 120);
}

VtkView::~VtkView()
{
    // Release VTK's GL objects with our context current, while it still exists.
    if (context() && ready_) {
        makeCurrent();
        releaseContext();
        doneCurrent();
    }
    if (context()) disconnect(context(), nullptr, this, nullptr);
    window_->RemoveAllObservers();
    interactor_->RemoveAllObservers();
}

vtkGenericOpenGLRenderWindow* VtkView::renderWindow() const
{
    return window_.Get();
}
vtkGenericRenderWindowInteractor* VtkView::interactor() const
{
    return interactor_.Get();
}

void VtkView::addRenderer(vtkRenderer* renderer)
{
    window_->AddRenderer(renderer);
    update();
}

void VtkView::initializeGL()
{
    // A new context (first show, or the widget moved to another top-level window).
    connect(context(), &QOpenGLContext::aboutToBeDestroyed, this, &VtkView::onContextAboutToBeDestroyed,
            Qt::UniqueConnection);
    window_->SetOwnContext(0);
    window_->SetReadyForRendering(true);
    window_->OpenGLInitContext();
    ready_ = true;
}

void VtkView::onContextAboutToBeDestroyed()
{
    makeCurrent();
    releaseContext();
    doneCurrent();
}

void VtkView::releaseContext()
{
    if (!ready_) return;
    window_->Finalize(); // releases the graphics resources of every renderer and actor
    window_->SetReadyForRendering(false);
    ready_ = false;
}

void VtkView::resizeGL(int, int)
{
    const qreal dpr = devicePixelRatioF();
    const int w = qRound(width() * dpr);
    const int h = qRound(height() * dpr);
    window_->SetSize(w, h);
    interactor_->UpdateSize(w, h);
    window_->SetDPI(qRound(72 * dpr)); // text sizes in points follow the screen's scale
}

void VtkView::paintGL()
{
    QOpenGLExtraFunctions* f = context()->extraFunctions();
    if (!ready_) {
        f->glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
        f->glClear(GL_COLOR_BUFFER_BIT);
        return;
    }
    QElapsedTimer timer;
    timer.start();
    inPaint_ = true;
    window_->Render(); // into VTK's own framebuffers (context made current by our observer)

    // Blit VTK's display framebuffer into the framebuffer Qt composes the widget from.
    f->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
    const GLenum drawBuffer = GL_COLOR_ATTACHMENT0;
    f->glDrawBuffers(1, &drawBuffer);
    const bool scissor = f->glIsEnabled(GL_SCISSOR_TEST) == GL_TRUE;
    if (scissor) {
        window_->GetState()->vtkglDisable(GL_SCISSOR_TEST);
        f->glDisable(GL_SCISSOR_TEST);
    }
    const qreal dpr = devicePixelRatioF();
    const int w = qRound(width() * dpr);
    const int h = qRound(height() * dpr);
    int* source = window_->GetRenderFramebuffer()->GetLastSize();
    window_->BlitDisplayFramebuffer(0, 0, 0, source[0], source[1], 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_LINEAR);

    // Opaque alpha: otherwise Mesa composes the view blended with what lies below it.
    GLboolean mask[4];
    f->glGetBooleanv(GL_COLOR_WRITEMASK, mask);
    f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    GLfloat clear[4];
    f->glGetFloatv(GL_COLOR_CLEAR_VALUE, clear);
    f->glClearColor(0, 0, 0, 1);
    f->glViewport(0, 0, w, h);
    f->glClear(GL_COLOR_BUFFER_BIT);
    f->glColorMask(mask[0], mask[1], mask[2], mask[3]);
    f->glClearColor(clear[0], clear[1], clear[2], clear[3]);
    if (scissor) {
        window_->GetState()->vtkglEnable(GL_SCISSOR_TEST);
        f->glEnable(GL_SCISSOR_TEST);
    }
    inPaint_ = false;
    ++frames_;
    paintSeconds_ += static_cast<double>(timer.nsecsElapsed()) * 1e-9;
}

QImage VtkView::grabImage()
{
    return grabFramebuffer();
}

void VtkView::onWindowEvent(vtkObject*, unsigned long eventId, void* callData)
{
    switch (eventId) {
    case vtkCommand::WindowMakeCurrentEvent:
        // Not QOpenGLWidget::makeCurrent(): that rebinds Qt's framebuffer in the middle of VTK's
        // render ("FBO incomplete", a blank view). Only the context, on its own surface.
        if (context()) context()->makeCurrent(context()->surface());
        break;
    case vtkCommand::WindowIsCurrentEvent: {
        bool& current = *static_cast<bool*>(callData);
        const QOpenGLContext* c = QOpenGLContext::currentContext();
        current = c != nullptr && c == context() && c->surface() == context()->surface();
        break;
    }
    case vtkCommand::WindowFrameEvent:
        if (!inPaint_) update();
        break;
    default: break;
    }
}

void VtkView::onInteractorRender(vtkObject*, unsigned long, void*)
{
    update();
}

void VtkView::setEventPosition(const QPointF& pos, Qt::KeyboardModifiers modifiers)
{
    const qreal dpr = devicePixelRatioF();
    interactor_->SetEventInformationFlipY(qRound(pos.x() * dpr), qRound(pos.y() * dpr),
                                          (modifiers & Qt::ControlModifier) ? 1 : 0,
                                          (modifiers & Qt::ShiftModifier) ? 1 : 0);
    interactor_->SetAltKey((modifiers & Qt::AltModifier) ? 1 : 0);
}

void VtkView::mousePressEvent(QMouseEvent* event)
{
    setEventPosition(event->position(), event->modifiers());
    switch (event->button()) {
    case Qt::LeftButton: interactor_->InvokeEvent(vtkCommand::LeftButtonPressEvent); break;
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonPressEvent); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonPressEvent); break;
    default: QOpenGLWidget::mousePressEvent(event); return;
    }
    event->accept();
}

void VtkView::mouseReleaseEvent(QMouseEvent* event)
{
    setEventPosition(event->position(), event->modifiers());
    switch (event->button()) {
    case Qt::LeftButton: interactor_->InvokeEvent(vtkCommand::LeftButtonReleaseEvent); break;
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonReleaseEvent); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonReleaseEvent); break;
    default: QOpenGLWidget::mouseReleaseEvent(event); return;
    }
    event->accept();
}

void VtkView::mouseDoubleClickEvent(QMouseEvent* event)
{
    // VTK recognises double clicks by the repeat count on a press.
    setEventPosition(event->position(), event->modifiers());
    interactor_->SetRepeatCount(1);
    mousePressEvent(event);
    interactor_->SetRepeatCount(0);
}

void VtkView::mouseMoveEvent(QMouseEvent* event)
{
    setEventPosition(event->position(), event->modifiers());
    interactor_->InvokeEvent(vtkCommand::MouseMoveEvent);
    event->accept();
}

void VtkView::wheelEvent(QWheelEvent* event)
{
    setEventPosition(event->position(), event->modifiers());
    const int delta = event->angleDelta().y();
    if (delta > 0) {
        interactor_->InvokeEvent(vtkCommand::MouseWheelForwardEvent);
    } else if (delta < 0) {
        interactor_->InvokeEvent(vtkCommand::MouseWheelBackwardEvent);
    }
    event->accept();
}

void VtkView::enterEvent(QEnterEvent* event)
{
    interactor_->InvokeEvent(vtkCommand::EnterEvent);
    QOpenGLWidget::enterEvent(event);
}

void VtkView::leaveEvent(QEvent* event)
{
    interactor_->InvokeEvent(vtkCommand::LeaveEvent);
    QOpenGLWidget::leaveEvent(event);
}

} // namespace ns::ui
