#pragma once
// One image view (issue 12): a slice of the loaded volume resliced along one of the six planes
// (ui/slice_geometry), with window/level, scrolling and the slice position in mm, and the plan,
// the needle, its tip, the target and the critical structure overlaid (robot coordinates through
// the registration). On the patient's planes a click gives the point under the mouse (the target;
// Shift+click the entry) as a signal, shown as a cross. One VTK render window (the project's
// VtkView host); the VTK pipeline is vtkImageReslice on the volume's voxels (not copied) into a
// vtkImageActor, and the overlays are line polydata in the plane's own coordinates (mm).
//
// Mouse: left click picks, right drag changes window (left-right) and level (up-down), the wheel
// scrolls. Keys (while focused): on the patient's planes the arrows move a crosshair by one voxel
// (the volume's finest spacing) and Enter picks at it (Shift+Enter: the entry), the same path as a
// click, so that a pick needs no mouse; its position (LPS, voxel, value, and robot when registered)
// is crosshairText(), announced by crosshairMoved(). PgUp/PgDn scroll one voxel (on the needle's
// planes Up/Down too), Shift+Left/Right narrow/widen the window (on the needle's planes
// Left/Right too), Shift+Up/Down raise/lower the level by 10 HU, 1-4 the presets
// (kWindowLevelPresets).
// What is shown comes from setState(); the slice position and window/level are the view's own
// (like a camera), readable and settable.
#include "ui/slice_geometry.hpp"
#include "ui/slice_view_state.hpp"
#include "ui/vtk_view.hpp"

#include <QPointF>
#include <QString>
#include <array>
#include <optional>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkCellArray;
class vtkImageActor;
class vtkImageData;
class vtkImageReslice;
class vtkPoints;
class vtkPolyData;
class vtkTextActor;

namespace ns::ui {

/// A picked point: LPS (m) and its continuous voxel index.
struct ImagePick {
    Vec3 lps = Vec3::Zero();
    Vec3 ijk = Vec3::Zero();
};

class SliceView : public VtkView {
    Q_OBJECT
public:
    /// Overlay layers, each one colour.
    enum Layer {
        kPlanLayer,
        kNeedleLayer,
        kTipLayer,
        kCriticalLayer,
        kTargetPickLayer,
        kEntryPickLayer,
        kCrosshairLayer,
        kLayerCount
    };

    explicit SliceView(SliceOrientation orientation, QWidget* parent = nullptr);
    ~SliceView() override;

    SliceOrientation orientation() const { return orientation_; }
    /// Shows the state (a new volume centres the slice on it).
    void setState(const ImageViewState& state);
    /// A slice is shown: a volume, and for the needle planes a registration and the needle.
    bool showsImage() const { return showing_; }

    WindowLevel windowLevel() const { return windowLevel_; }
    void setWindowLevel(const WindowLevel& wl);
    /// Patient's planes: the slice's LPS coordinate along scrollAxis() (m), kept inside the
    /// volume's box; needle planes: the offset along the plane's normal (m).
    double slicePosition() const { return position_; }
    void setSlicePosition(double position);
    /// Moves by steps voxels (sliceStep() each).
    void scrollSlices(int steps);
    double sliceStep() const;
    /// Patient's planes: moves the slice through the point (LPS, m); the needle's: nothing.
    void showPoint(const Vec3& lps);

    /// The plane shown now (LPS), and the field of pixels resliced on it.
    const SlicePlane& plane() const { return plane_; }
    const SliceField& field() const { return field_; }
    /// The LPS point under a widget position (logical pixels); nullopt without an image.
    std::optional<Vec3> lpsAt(const QPointF& pos) const;
    /// The widget position (logical pixels) where an LPS point is drawn (projected on the plane).
    QPointF positionOf(const Vec3& lps) const;
    /// "Axial  S -402.0 mm" (patient's planes) or "Needle in plane  +0.0 mm"; "W 400  L 40".
    QString positionText() const;
    QString windowLevelText() const;
    /// The last picks (none before the first).
    std::optional<ImagePick> targetPick() const { return targetPick_; }
    std::optional<ImagePick> entryPick() const { return entryPick_; }
    /// Forgets the pick markers.
    void clearPicks();
    /// The keyboard's crosshair (LPS, m, on the shown plane, following it when it scrolls); none on
    /// the needle's planes or before it is first shown (focus, an arrow key, a pick).
    std::optional<Vec3> crosshair() const;
    /// Moves it by whole voxels right (+) / up (+) on the screen.
    void moveCrosshair(int right, int up);
    /// Picks at the crosshair (Enter), as a click there does; false without one or outside the volume.
    bool pickAtCrosshair(bool entry);
    /// "Axial crosshair: LPS (x, y, z) mm, voxel (i, j, k), 70 HU[, robot (x, y, z) mm]"; empty without one.
    QString crosshairText() const;
    /// The overlays drawn at all (on by default; "O" toggles).
    void setOverlaysVisible(bool on);
    /// For tests: the overlay layer's actor and colour.
    vtkActor* layerActor(Layer layer) const;
    static Vec3 layerColour(Layer layer);

signals:
    void targetPicked(const ns::ui::ImagePick& pick);
    void entryPicked(const ns::ui::ImagePick& pick);
    void windowLevelChanged(const ns::ui::WindowLevel& wl);
    void slicePositionChanged(double position);
    void crosshairMoved(const QString& text);

protected:
    bool event(QEvent* event) override;
    void resizeEvent(QResizeEvent* event) override;
    void mousePressEvent(QMouseEvent* event) override;
    void mouseReleaseEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void mouseDoubleClickEvent(QMouseEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void keyPressEvent(QKeyEvent* event) override;
    void focusInEvent(QFocusEvent* event) override;

private:
    struct LineLayer {
        vtkSmartPointer<vtkPoints> points;
        vtkSmartPointer<vtkCellArray> lines;
        vtkSmartPointer<vtkPolyData> data;
        vtkSmartPointer<vtkActor> actor;
        void clear();
        void polyline(const std::vector<Eigen::Vector2d>& pts, bool closed);
        void segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b);
        void dashed(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double onMm, double offMm);
        void circle(const Eigen::Vector2d& c, double radiusMm);
        void cross(const Eigen::Vector2d& c, double halfMm);
        void commit(bool visible);
    };

    void buildPipeline();
    void buildTexts();
    void setVolume(const std::shared_ptr<const imaging::Volume>& volume);
    /// The plane for the state and position; false when the view has nothing to show.
    bool computePlane();
    void applyPlane();
    void updateOverlays();
    void updateTexts();
    void fitCamera();
    void refresh();
    bool handlesKey(const QKeyEvent* event) const;
    void pick(const QPointF& pos, bool entry);
    bool pickAt(const Vec3& lps, bool entry);
    void showCrosshair();
    void handleArrow(int key, bool shift);
    Eigen::Vector2d onPlane(const Vec3& lps) const;

    SliceOrientation orientation_;
    ImageViewState state_;
    std::shared_ptr<const imaging::Volume> volume_;
    WindowLevel windowLevel_ = kWindowLevelPresets[0].windowLevel;
    double position_ = 0;
    SlicePlane plane_;
    SliceField field_;
    bool showing_ = false;
    bool overlaysVisible_ = true;
    std::optional<ImagePick> targetPick_, entryPick_;
    std::optional<Eigen::Vector2d> crosshair_; ///< mm, in the plane's own coordinates
    Eigen::Matrix4d shownAxes_ = Eigen::Matrix4d::Zero();

    vtkSmartPointer<vtkRenderer> renderer_;
    vtkSmartPointer<vtkImageData> input_;
    vtkSmartPointer<vtkImageReslice> reslice_;
    vtkSmartPointer<vtkImageActor> image_;
    std::array<LineLayer, kLayerCount> layers_{};
    vtkSmartPointer<vtkTextActor> title_, wlText_, message_;
    std::array<vtkSmartPointer<vtkTextActor>, 4> edgeLetters_{}; ///< right, left, top, bottom

    // Mouse: a left press becomes a pick on release unless it moved; a right drag is window/level.
    QPointF pressPos_;
    bool leftDown_ = false, leftMoved_ = false, rightDown_ = false;
    WindowLevel dragStart_{};
};

} // namespace ns::ui
