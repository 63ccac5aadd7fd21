#include "ui/vtk_view.hpp"

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vtkCommand.h>
#include <vtkCullerCollection.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

namespace ns::ui {

namespace {
constexpr QRgb kBlank = 0xff1a1a1f; // painted where no GL context is available
static_assert(std::endian::native == std::endian::little, "the read-back swizzle assumes little-endian words");

/// Pixels [from, to) of a read-back row: bytes R G B A (a little-endian word 0xAABBGGRR) to
/// QImage's 0xffRRGGBB, opaque whatever VTK left in alpha. A plain loop the compiler vectorises.
void swizzleRow(const std::uint32_t* __restrict src, std::uint32_t* __restrict dst, int from, int to)
{
    for (int x = from; x < to; ++x) {
        const std::uint32_t p = src[x];
        dst[x] = 0xff000000u | ((p & 0xffu) << 16) | (p & 0xff00u) | ((p >> 16) & 0xffu);
    }
}
} // namespace

VtkView::VtkView(QWidget* parent) : QWidget(parent)
{
    allViews().push_back(this);
    window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    // Nothing may render before a context is made for VTK.
    window_->SetReadyForRendering(false);
    // VTK stops at its render framebuffer (no swap: no copy into its display framebuffer, which
    // was 7 % of the GUI thread's time with everything moving); we read the picture back from there.
    window_->SetFrameBlitModeToNoBlit();
    window_->SwapBuffersOff();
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
    // only ever renders inside paintEvent (or grabImage), with our context current.
    interactor_->EnableRenderOff();
    interactor_->AddObserver(vtkCommand::RenderEvent, this, &VtkView::onInteractorRender);
    interactor_->Initialize();

    // Every pixel is painted from the image: no background erase.
    setAttribute(Qt::WA_OpaquePaintEvent);
    setAttribute(Qt::WA_NoSystemBackground);
    setMouseTracking(true);
    setFocusPolicy(Qt::StrongFocus);
    setMinimumSize(160, 120);
}

VtkView::~VtkView()
{
    std::erase(allViews(), this);
    // Release VTK's GL objects with our context current, while it still exists.
    if (ready_ && makeCurrent()) {
        window_->Finalize(); // releases the graphics resources of every renderer and actor
        context_->doneCurrent();
    }
    window_->SetReadyForRendering(false);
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
    // No frustum culling: our scenes are a few dozen props, nearly all in view, and the culler
    // asked every prop for its bounds at every frame (through its mapper's pipeline update): 8 %
    // of the GUI thread with everything moving, to skip nearly nothing.
    renderer->GetCullers()->RemoveAllItems();
    window_->AddRenderer(renderer);
    requestRender();
}

bool VtkView::ensureContext()
{
    if (ready_) return true;
    if (contextFailed_) return false;
    // Our own context (the default surface format, sharing with Qt's global context) on an
    // offscreen surface: VTK draws into framebuffer objects, never into the surface itself.
    surface_ = std::make_unique<QOffscreenSurface>();
    surface_->setFormat(QSurfaceFormat::defaultFormat());
    surface_->create();
    context_ = std::make_unique<QOpenGLContext>();
    context_->setFormat(QSurfaceFormat::defaultFormat());
    if (QOpenGLContext* share = QOpenGLContext::globalShareContext()) context_->setShareContext(share);
    if (!surface_->isValid() || !context_->create() || !context_->makeCurrent(surface_.get())) {
        qWarning("VtkView: no OpenGL context on this platform; the 3D view stays blank");
        contextFailed_ = true;
        context_.reset();
        surface_.reset();
        return false;
    }
    window_->SetOwnContext(0);
    window_->SetReadyForRendering(true);
    window_->OpenGLInitContext();
    ready_ = true;
    return true;
}

bool VtkView::makeCurrent()
{
    return context_ && surface_ && context_->makeCurrent(surface_.get());
}

QSize VtkView::deviceSize() const
{
    const qreal dpr = devicePixelRatioF();
    return {std::max(1, qRound(width() * dpr)), std::max(1, qRound(height() * dpr))};
}

void VtkView::resizeEvent(QResizeEvent* event)
{
    const QSize s = deviceSize();
    window_->SetSize(s.width(), s.height());
    interactor_->UpdateSize(s.width(), s.height());
    window_->SetDPI(qRound(72 * devicePixelRatioF())); // text sizes in points follow the screen's scale
    dirty_ = true;
    insetDirty_ = true;
    QWidget::resizeEvent(event);
}

std::vector<VtkView*>& VtkView::allViews()
{
    static std::vector<VtkView*> views; // GUI thread only
    return views;
}

bool VtkView::renderFrame(bool renderOthers)
{
    if (dirty_ || !rendered_) {
        if (!renderScene()) return false;
    }
    if (renderOthers) renderOtherDirtyViews();
    return readBack();
}

bool VtkView::renderScene()
{
    if (!ensureContext() || !makeCurrent()) return false;
    QElapsedTimer timer;
    timer.start();
    const QSize s = deviceSize();
    int* size = window_->GetSize();
    if (size[0] != s.width() || size[1] != s.height()) {
        window_->SetSize(s.width(), s.height());
        interactor_->UpdateSize(s.width(), s.height());
    }
    // The inset is drawn when it changed, else its pixels stay those of the image's last frame.
    const bool keepInset = inset_ && !insetDirty_ && image_.size() == s;
    if (inset_) inset_->SetDraw(keepInset ? 0 : 1);
    inRender_ = true;
    dirty_ = false;
    insetDirty_ = false;
    window_->Render(); // into VTK's own framebuffers (context made current by our observer)
    inRender_ = false;
    context_->functions()->glFlush(); // the driver's threads rasterise while we go on
    if (inset_ && !keepInset) ++insetFrames_;
    keptInset_ = keepInset ? insetRect(s) : QRect();
    rendered_ = true;
    paintSeconds_ += static_cast<double>(timer.nsecsElapsed()) * 1e-9;
    return true;
}

void VtkView::renderOtherDirtyViews()
{
    // A window pass paints its views one after the other. Each view's read-back waits for the
    // driver to rasterise its frame, and with software OpenGL that left a core idle while the
    // GUI thread waited, then the rasteriser idle while the GUI thread worked on the next view.
    // Rendering every changed view first (a changed view's update() is pending: it is painted in
    // this pass of the event loop, in this window or another) lets the rasteriser work on one view's
    // pixels while the GUI thread draws the next; each view then only reads its frame back.
    for (VtkView* v : allViews()) {
        if (v == this || !v->dirty_ || !v->ready_ || !v->isVisible() || v->visibleRegion().isEmpty()) continue;
        v->renderScene();
    }
}

bool VtkView::readBack()
{
    if (!rendered_ || !makeCurrent()) return false;
    QElapsedTimer timer;
    timer.start();
    rendered_ = false;
    const QSize s = deviceSize();
    const QRect kept = keptInset_;

    // Read VTK's render framebuffer back (bottom row first), through VTK's state cache.
    vtkOpenGLFramebufferObject* fbo = window_->GetRenderFramebuffer();
    int* last = fbo->GetLastSize();
    const int w = std::min(last[0], s.width());
    const int h = std::min(last[1], s.height());
    if (image_.size() != s || image_.format() != QImage::Format_RGB32) {
        image_ = QImage(s, QImage::Format_RGB32);
        image_.fill(kBlank);
    }
    image_.setDevicePixelRatio(devicePixelRatioF());
    if (w > 0 && h > 0) {
        vtkOpenGLState* state = window_->GetState();
        state->PushReadFramebufferBinding();
        fbo->Bind(GL_READ_FRAMEBUFFER);
        fbo->ActivateReadBuffer(0);
        state->vtkglPixelStorei(GL_PACK_ALIGNMENT, 4);
        // RGBA bytes, the framebuffer's own layout: Mesa copies them as they are (asking for BGRA
        // made it convert through a staging texture allocated on every read).
        rows_.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
        context_->functions()->glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rows_.data());
        state->PopReadFramebufferBinding();
        for (int y = 0; y < h; ++y) {
            const std::uint32_t* src = rows_.data() + static_cast<std::size_t>(h - 1 - y) * w;
            auto* dst = reinterpret_cast<std::uint32_t*>(image_.scanLine(y));
            // A kept inset's row part is skipped: the last frame's pixels are still there.
            const bool inKept = y >= kept.top() && y <= kept.bottom();
            const int skipFrom = inKept ? std::clamp(kept.left(), 0, w) : w;
            const int skipTo = inKept ? std::clamp(kept.right() + 1, 0, w) : w;
            swizzleRow(src, dst, 0, skipFrom);
            swizzleRow(src, dst, skipTo, w);
        }
    }
    ++frames_;
    paintSeconds_ += static_cast<double>(timer.nsecsElapsed()) * 1e-9;
    emit frameRendered();
    return true;
}

void VtkView::requestRender()
{
    dirty_ = true;
    update();
}

void VtkView::setInset(vtkRenderer* inset)
{
    if (inset_ && inset_ != inset) inset_->SetDraw(1);
    inset_ = inset;
    requestInsetRender();
}

void VtkView::requestInsetRender()
{
    insetDirty_ = true;
    requestRender();
}

QRect VtkView::insetRect(const QSize& size) const
{
    // The pixels VTK gives the inset's viewport in this window (lower left origin, y up), as
    // image rows (top row first).
    int w = 0, h = 0, x0 = 0, y0 = 0;
    inset_->GetTiledSizeAndOrigin(&w, &h, &x0, &y0);
    if (w <= 0 || h <= 0) return {};
    return QRect(x0, size.height() - (y0 + h), w, h);
}

void VtkView::paintEvent(QPaintEvent* event)
{
    QPainter painter(this);
    // Draw on change: an exposure, a sibling's repaint or the window's poll shows the last frame.
    const bool current = renderOnRequest_ && !dirty_ && !rendered_ && ready_ && image_.size() == deviceSize() &&
                         image_.devicePixelRatio() == devicePixelRatioF();
    if (current) {
        painter.setCompositionMode(QPainter::CompositionMode_Source);
        painter.drawImage(QPointF(0, 0), image_);
        return;
    }
    if (!renderFrame(true)) {
        painter.fillRect(event->rect(), QColor::fromRgb(kBlank));
        return;
    }
    painter.setCompositionMode(QPainter::CompositionMode_Source);
    painter.drawImage(QPointF(0, 0), image_);
}

QImage VtkView::grabImage()
{
    if (!renderFrame()) {
        QImage blank(deviceSize(), QImage::Format_RGB32);
        blank.fill(kBlank);
        return blank;
    }
    update(); // the widget shows the same frame
    return image_.copy();
}

void VtkView::onWindowEvent(vtkObject*, unsigned long eventId, void* callData)
{
    switch (eventId) {
    case vtkCommand::WindowMakeCurrentEvent: makeCurrent(); break;
    case vtkCommand::WindowIsCurrentEvent: {
        bool& current = *static_cast<bool*>(callData);
        const QOpenGLContext* c = QOpenGLContext::currentContext();
        current = c != nullptr && c == context_.get() && c->surface() == surface_.get();
        break;
    }
    case vtkCommand::WindowFrameEvent:
        if (!inRender_) requestInsetRender();
        break;
    default: break;
    }
}

void VtkView::onInteractorRender(vtkObject*, unsigned long, void*)
{
    requestInsetRender(); // a camera moved: perhaps the inset's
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
    default: QWidget::mousePressEvent(event); return;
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
    default: QWidget::mouseReleaseEvent(event); return;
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
    QWidget::enterEvent(event);
}

void VtkView::leaveEvent(QEvent* event)
{
    interactor_->InvokeEvent(vtkCommand::LeaveEvent);
    QWidget::leaveEvent(event);
}

} // namespace ns::ui
