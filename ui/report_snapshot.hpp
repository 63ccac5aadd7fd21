#pragma once
// The report's 3D snapshots: the slave scene (ui/slave_scene: plates, legs, needle, phantom,
// planned line, tip trajectory) at each insertion pass's deepest point (where the insertion
// ended and the tip was judged, not the pose after retraction), rendered offscreen by VTK
// (vtkRenderWindow with offscreen rendering, vtkWindowToImageFilter) into a QImage.
// Debian's VTK renders through GLX only: without an X display with GLX (e.g. Xvfb) it would
// abort, so the display is checked first and the result then says why there is no image.
#include "core/text/result.hpp"

#include <QImage>
#include <QString>
#include <vector>

namespace ns {
class SessionReader;
struct InsertionPass;
} // namespace ns

namespace ns::ui {

struct SnapshotResult {
    QImage image;        ///< null when not rendered
    QString unavailable; ///< why not (empty when rendered)
    QString caption;     ///< what the image shows (time, depth, tip to target), for the report
};

/// Why an offscreen VTK render cannot run in this process (empty when it can): DISPLAY not set,
/// the X display cannot be opened, or it has no GLX extension.
QString offscreenGlUnavailableReason();

/// Renders the pose at a pass's deepest point (that sample's slave pose and needle depth, the
/// pass's target and planned line, the tip trajectory of the pass up to that sample) at width x
/// height pixels. A missing GL context or a stored configuration that cannot be read is no error:
/// the result says so (`unavailable`). The Error of a damaged session (the reader's message).
Result<SnapshotResult> renderPassSnapshot(const SessionReader& reader, const InsertionPass& pass, int width = 1200,
                                          int height = 800);

/// One snapshot per insertion pass of the session (core/session/session_summary), in order; a
/// session without a plan gets one snapshot of its deepest point. The Error of a damaged session.
Result<std::vector<SnapshotResult>> renderPassSnapshots(const SessionReader& reader, int width = 1200,
                                                        int height = 800);

} // namespace ns::ui
