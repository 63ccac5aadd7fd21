#pragma once
// The registration file (`needlesteer register --out FILE`, read by `needlesteer plan`): JSON,
// millimetres, the rigid transform image (LPS) -> robot (the slave's base frame), the fiducials
// used (their image and robot positions and errors) and the FRE.
//
//   {"format": "needlesteer-registration", "version": 1,
//    "image_to_robot": {"rotation": [[r00, r01, r02], [r10, ...], [r20, ...]], "translation_mm": [x, y, z]},
//    "fre_mm": F, "collinearity": C, "warnings": ["..."],
//    "fiducials": [{"label": "bead1", "image_mm": [x, y, z], "robot_mm": [x, y, z], "error_mm": e}, ...]}
//
// robot = rotation * image + translation. "fiducials" may be empty (then no TRE estimate).
#include "core/config/json_reader.hpp"
#include "core/imaging/registration.hpp"
#include "core/text/result.hpp"

#include <string>
#include <vector>

namespace ns::cli {

struct RegistrationFiducial {
    std::string label;
    Eigen::Vector3d image = Eigen::Vector3d::Zero(), robot = Eigen::Vector3d::Zero(); ///< m
    double error = 0;                                                                 ///< m
};

struct RegistrationFile {
    imaging::RigidTransform imageToRobot;
    double fre = 0; ///< m
    std::vector<RegistrationFiducial> fiducials;
    std::vector<std::string> warnings;
};

constexpr const char* kRegistrationFormat = "needlesteer-registration";
constexpr int kRegistrationVersion = 1;

Json registrationJson(const RegistrationFile& r, double collinearity);
/// Reads and checks the file: the format and version, a proper rotation (orthonormal within 1e-6,
/// determinant +1), finite numbers. The error names the file and the field.
Result<RegistrationFile> readRegistrationFile(const std::string& path);

/// The expected TRE (m) at `targetRobot` from the file's fiducials, their FLE estimated from the
/// FRE (FLE = FRE / sqrt(1 - 2/N)); negative when the file has fewer than 3 fiducials.
double registrationTre(const RegistrationFile& r, const Eigen::Vector3d& targetRobot);

} // namespace ns::cli
