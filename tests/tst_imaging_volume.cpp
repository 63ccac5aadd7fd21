// Volumes: NRRD (attached, detached, raw, gzip, oblique, RAS), MetaImage (.mha with
// TransformMatrix, .mhd, compressed), a DICOM series made by GDCM's own command-line tools
// (gdcmimg, gdcmanon) from raw slices, the project's NRRD and DICOM writers read back, and every
// bad-file refusal. Known voxels are checked at their LPS positions.
#include "core/imaging/dicom_series.hpp"
#include "core/imaging/metaimage_io.hpp"
#include "core/imaging/nrrd_io.hpp"
#include "core/imaging/volume_io.hpp"
#include "core/imaging/voxel_data.hpp"
#include "support/test_support.hpp"

#include <Eigen/Geometry>
#include <QProcess>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

using namespace ns;
using namespace ns::imaging;

namespace {

// Voxel value of the synthetic test volumes: distinct per voxel, negative values included.
std::int16_t pattern(int i, int j, int k)
{
    return static_cast<std::int16_t>(100 * k + 10 * j + i - 50);
}

std::string patternBytes(int ni, int nj, int nk, bool bigEndian = false)
{
    std::string bytes;
    for (int k = 0; k < nk; ++k)
        for (int j = 0; j < nj; ++j)
            for (int i = 0; i < ni; ++i) {
                const auto u = static_cast<std::uint16_t>(pattern(i, j, k));
                const char lo = static_cast<char>(u & 0xff), hi = static_cast<char>(u >> 8);
                bytes += bigEndian ? std::string{hi, lo} : std::string{lo, hi};
            }
    return bytes;
}

void writeFile(const std::string& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string gzip(const std::string& bytes)
{
    const auto z = deflateBytes(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), true);
    return std::string(reinterpret_cast<const char*>(z.data()), z.size());
}

void checkVoxelsAt(const Volume& v, const Eigen::Vector3d& originMm, const Eigen::Matrix3d& axesMm)
{
    // axesMm: columns = the LPS step (mm) of one voxel along i, j, k.
    for (int k = 0; k < v.dims[2]; ++k)
        for (int j = 0; j < v.dims[1]; ++j)
            for (int i = 0; i < v.dims[0]; ++i) {
                const Eigen::Vector3d expected = (originMm + axesMm * Eigen::Vector3d(i, j, k)) * 1e-3;
                QVERIFY2((v.ijkToLps(Eigen::Vector3d(i, j, k)) - expected).norm() < 1e-9,
                         qPrintable(QString("voxel %1 %2 %3").arg(i).arg(j).arg(k)));
                QCOMPARE(v.at(i, j, k), pattern(i, j, k));
                QVERIFY((v.lpsToIjk(expected) - Eigen::Vector3d(i, j, k)).norm() < 1e-9);
            }
}

std::string mm(double v)
{
    return QString::number(v, 'g', 17).toStdString();
}

QString tool(const char* name)
{
    return QStandardPaths::findExecutable(name);
}

bool run(const QString& program, const QStringList& args)
{
    QProcess p;
    p.start(program, args);
    if (!p.waitForFinished(30000)) return false;
    if (p.exitCode() != 0) qWarning() << program << args << p.readAllStandardError();
    return p.exitStatus() == QProcess::NormalExit && p.exitCode() == 0;
}

struct DicomSlice {
    Eigen::Vector3d ippMm;
    std::array<double, 6> iop{1, 0, 0, 0, 1, 0};
    int k = 0; // pattern slice index
    std::string series = "1.2.826.0.1.3680043.9.7777.1.2";
    QString pixelSpacing = "0.8\\0.6"; // mm: between rows, between columns
};

// A slice made by GDCM's tools from raw int16 pixels: gdcmimg makes the CT image, gdcmanon's
// dumb mode writes position, orientation, spacing and rescale (stored = HU + 1000).
bool makeSlice(const QString& dir, const QString& name, int cols, int rows, const DicomSlice& s)
{
    std::string raw;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i) {
            const auto u = static_cast<std::uint16_t>(pattern(i, j, s.k) + 1000);
            raw += std::string{static_cast<char>(u & 0xff), static_cast<char>(u >> 8)};
        }
    const QString rawPath = dir + "/" + name + ".raw", tmp = dir + "/" + name + ".tmp";
    writeFile(rawPath.toStdString(), raw);
    if (!run(tool("gdcmimg"), {"--size", QString("%1,%2").arg(cols).arg(rows), "--depth", "16", "--sign", "1", "-C",
                               "1.2.840.10008.5.1.4.1.1.2", "-T", "1.2.826.0.1.3680043.9.7777.1", "-S",
                               QString::fromStdString(s.series), "-i", rawPath, "-o", tmp}))
        return false;
    const auto ds = [](std::initializer_list<double> v) {
        QStringList parts;
        for (double x : v)
            parts << QString::number(x, 'g', 12);
        return parts.join("\\");
    };
    const QStringList args = {"--dumb",
                              "--replace",
                              "0020,0032=" + ds({s.ippMm[0], s.ippMm[1], s.ippMm[2]}),
                              "--replace",
                              "0020,0037=" + ds({s.iop[0], s.iop[1], s.iop[2], s.iop[3], s.iop[4], s.iop[5]}),
                              "--replace",
                              "0028,0030=" + s.pixelSpacing,
                              "--replace",
                              "0028,1052=-1000",
                              "--replace",
                              "0028,1053=1",
                              "--replace",
                              "0008,0060=CT",
                              "-i",
                              tmp,
                              "-o",
                              dir + "/" + name};
    const bool ok = run(tool("gdcmanon"), args);
    QFile::remove(rawPath);
    QFile::remove(tmp);
    return ok;
}

// Oblique orientation: rows along a, columns along b, normal a x b.
const Eigen::Matrix3d kOblique =
    (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()))
        .toRotationMatrix();

DicomSlice obliqueSlice(int k, double stepMm)
{
    DicomSlice s;
    s.k = k;
    s.ippMm = Eigen::Vector3d(-20, 35, 110) + kOblique.col(2) * stepMm * k;
    for (int r = 0; r < 3; ++r) {
        s.iop[static_cast<std::size_t>(r)] = kOblique(r, 0);
        s.iop[static_cast<std::size_t>(3 + r)] = kOblique(r, 1);
    }
    return s;
}

bool needGdcmTools()
{
    return !tool("gdcmimg").isEmpty() && !tool("gdcmanon").isEmpty();
}

#define REQUIRE_ERROR(result, needle)                                                                                  \
    do {                                                                                                               \
        const auto& r_ = (result);                                                                                     \
        QVERIFY2(!r_.ok(), "accepted a bad file");                                                                     \
        const std::string m_ = r_.error().message();                                                                   \
        QVERIFY2(m_.find(needle) != std::string::npos, m_.c_str());                                                    \
    } while (0)

} // namespace

class TestImagingVolume : public QObject {
    Q_OBJECT

private slots:
    void nrrdObliqueAttachedRaw()
    {
        QTemporaryDir dir;
        const std::string path = dir.filePath("oblique.nrrd").toStdString();
        const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
        const Eigen::Vector3d spacing(0.7, 0.9, 2.5);
        Eigen::Matrix3d axes = rot * spacing.asDiagonal();
        std::string h = "NRRD0004\n# oblique\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
                        "sizes: 4 3 2\nspace directions:";
        for (int a = 0; a < 3; ++a)
            h += " (" + mm(axes(0, a)) + "," + mm(axes(1, a)) + "," + mm(axes(2, a)) + ")";
        h += "\nkinds: domain domain domain\nendian: big\nencoding: raw\nspace origin: "
             "(-12.5,30.25,-7)\n\n";
        writeFile(path, h + patternBytes(4, 3, 2, true));
        auto v = readVolume(path);
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        QCOMPARE(v->dims[0], 4);
        QCOMPARE(v->dims[2], 2);
        QVERIFY((v->spacing - spacing * 1e-3).norm() < 1e-12);
        checkVoxelsAt(*v, Eigen::Vector3d(-12.5, 30.25, -7), axes);
        QCOMPARE(v->valueRange().min, pattern(0, 0, 0));
        QCOMPARE(v->valueRange().max, pattern(3, 2, 1));
    }

    void nrrdRasIsConvertedToLps()
    {
        QTemporaryDir dir;
        const std::string path = dir.filePath("ras.nrrd").toStdString();
        const std::string h = "NRRD0005\ntype: int16\ndimension: 3\nspace: right-anterior-superior\nsizes: 4 3 2\n"
                              "space directions: (0.5,0,0) (0,0.5,0) (0,0,2)\nendian: little\nencoding: gzip\n"
                              "space origin: (10,20,30)\n\n";
        writeFile(path, h + gzip(patternBytes(4, 3, 2)));
        auto v = readVolume(path);
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        // RAS (10, 20, 30) is LPS (-10, -20, 30); +R is -L, +A is -P.
        Eigen::Matrix3d axes = Eigen::Vector3d(-0.5, -0.5, 2).asDiagonal();
        checkVoxelsAt(*v, Eigen::Vector3d(-10, -20, 30), axes);
        QCOMPARE(QString::fromStdString(v->patientOrientation()), QString("RAS"));
    }

    void nrrdDetachedHeader()
    {
        QTemporaryDir dir;
        writeFile(dir.filePath("data.raw").toStdString(), std::string(16, 'x') + patternBytes(4, 3, 2));
        const std::string h = "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 4 3 2\n"
                              "space directions: (1,0,0) (0,1,0) (0,0,1)\nendian: little\nencoding: raw\n"
                              "byte skip: 16\ndata file: data.raw\n";
        writeFile(dir.filePath("vol.nhdr").toStdString(), h);
        auto v = readVolume(dir.filePath("vol.nhdr").toStdString());
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        checkVoxelsAt(*v, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
    }

    void metaImageTransformMatrix()
    {
        QTemporaryDir dir;
        const std::string path = dir.filePath("oblique.mha").toStdString();
        // TransformMatrix row a = direction of axis a (ITK's layout): i along (0,1,0), j along
        // (-1,0,0), k along z.
        const std::string h = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
                              "CompressedData = False\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\n"
                              "Offset = 5 -6 7.5\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = PRS\n"
                              "ElementSpacing = 0.5 0.25 3\nDimSize = 4 3 2\nElementType = MET_SHORT\n"
                              "ElementDataFile = LOCAL\n";
        writeFile(path, h + patternBytes(4, 3, 2));
        auto v = readVolume(path);
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        Eigen::Matrix3d axes;
        axes.col(0) = Eigen::Vector3d(0, 0.5, 0);
        axes.col(1) = Eigen::Vector3d(-0.25, 0, 0);
        axes.col(2) = Eigen::Vector3d(0, 0, 3);
        checkVoxelsAt(*v, Eigen::Vector3d(5, -6, 7.5), axes);
        QCOMPARE(QString::fromStdString(v->patientOrientation()), QString("PRS"));
    }

    void metaImageDetachedAndCompressed()
    {
        QTemporaryDir dir;
        writeFile(dir.filePath("vol.raw").toStdString(), patternBytes(4, 3, 2, true));
        writeFile(dir.filePath("vol.mhd").toStdString(),
                  "NDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 1 1\nElementType = MET_SHORT\n"
                  "ElementByteOrderMSB = True\nElementDataFile = vol.raw\n");
        auto v = readVolume(dir.filePath("vol.mhd").toStdString());
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        checkVoxelsAt(*v, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());

        const auto zlib =
            deflateBytes(std::span(reinterpret_cast<const std::uint8_t*>(patternBytes(4, 3, 2).data()), 48), false);
        const std::string z(reinterpret_cast<const char*>(zlib.data()), zlib.size());
        writeFile(dir.filePath("z.mha").toStdString(), "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = "
                                                       "MET_SHORT\nCompressedData = True\n"
                                                       "CompressedDataSize = " +
                                                           std::to_string(z.size()) + "\nElementDataFile = LOCAL\n" +
                                                           z);
        auto c = readVolume(dir.filePath("z.mha").toStdString());
        QVERIFY2(c.ok(), c.ok() ? "" : c.error().message().c_str());
        checkVoxelsAt(*c, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
    }

    void otherTypesAreConverted()
    {
        QTemporaryDir dir;
        std::string floats;
        for (float f : {-1000.4f, 0.6f, 32767.0f, 12.5f})
            floats.append(reinterpret_cast<const char*>(&f), 4);
        writeFile(dir.filePath("f.mha").toStdString(), "NDims = 3\nDimSize = 2 2 1\nElementType = MET_FLOAT\n"
                                                       "ElementDataFile = LOCAL\n" +
                                                           floats);
        auto v = readVolume(dir.filePath("f.mha").toStdString());
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        QCOMPARE(v->voxels, (std::vector<std::int16_t>{-1000, 1, 32767, 13}));
        std::string big;
        const float tooBig = 40000.0f;
        for (int n = 0; n < 4; ++n)
            big.append(reinterpret_cast<const char*>(&tooBig), 4);
        writeFile(dir.filePath("big.mha").toStdString(), "NDims = 3\nDimSize = 2 2 1\nElementType = MET_FLOAT\n"
                                                         "ElementDataFile = LOCAL\n" +
                                                             big);
        REQUIRE_ERROR(readVolume(dir.filePath("big.mha").toStdString()), "does not fit a 16-bit");
    }

    void dicomSeriesFromGdcmTools()
    {
        if (!needGdcmTools()) QSKIP("gdcmimg / gdcmanon (libgdcm-tools) not installed: scripts/install-deps.sh --test");
        QTemporaryDir dir;
        const QString series = dir.filePath("series");
        QDir().mkpath(series);
        // File names in another order than the positions: the reader sorts along the normal.
        const char* names[] = {"c.dcm", "a.dcm", "b.dcm"};
        for (int k = 0; k < 3; ++k)
            QVERIFY(makeSlice(series, names[k], 4, 3, obliqueSlice(k, 1.5)));
        auto v = readVolume(series.toStdString());
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        QCOMPARE(v->modality, std::string("CT"));
        QCOMPARE(v->dims[0], 4);
        QCOMPARE(v->dims[1], 3);
        QCOMPARE(v->dims[2], 3);
        Eigen::Matrix3d axes;
        axes.col(0) = kOblique.col(0) * 0.6; // Pixel Spacing 0.8\0.6: rows 0.8 apart, columns 0.6
        axes.col(1) = kOblique.col(1) * 0.8;
        axes.col(2) = kOblique.col(2) * 1.5;
        // The pixels are stored as HU + 1000 with intercept -1000: the pattern comes back in HU.
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 4; ++i) {
                    const Eigen::Vector3d lps =
                        (Eigen::Vector3d(-20, 35, 110) + axes * Eigen::Vector3d(i, j, k)) * 1e-3;
                    QVERIFY((v->ijkToLps(Eigen::Vector3d(i, j, k)) - lps).norm() < 1e-6);
                    QCOMPARE(v->at(i, j, k), pattern(i, j, k));
                }
    }

    void dicomBadSeries()
    {
        if (!needGdcmTools()) QSKIP("gdcmimg / gdcmanon (libgdcm-tools) not installed: scripts/install-deps.sh --test");
        QTemporaryDir dir;
        const auto folder = [&](const char* name) {
            const QString f = dir.filePath(name);
            QDir().mkpath(f);
            return f;
        };
        const QString gap = folder("gap");
        for (int k : {0, 1, 3, 4})
            QVERIFY(makeSlice(gap, QString("s%1.dcm").arg(k), 4, 3, obliqueSlice(k, 2)));
        REQUIRE_ERROR(readDicomSeries(gap.toStdString()), "missing slices: 1 between");

        const QString uneven = folder("uneven");
        int n = 0;
        for (double at : {0.0, 2.0, 4.0, 7.0}) {
            DicomSlice s = obliqueSlice(0, 0);
            s.ippMm += kOblique.col(2) * at;
            QVERIFY(makeSlice(uneven, QString("s%1.dcm").arg(n++), 4, 3, s));
        }
        REQUIRE_ERROR(readDicomSeries(uneven.toStdString()), "inconsistent slice spacing");

        const QString twoOrientations = folder("orientations");
        QVERIFY(makeSlice(twoOrientations, "a.dcm", 4, 3, obliqueSlice(0, 2)));
        DicomSlice axial = obliqueSlice(1, 2);
        axial.iop = {1, 0, 0, 0, 1, 0};
        QVERIFY(makeSlice(twoOrientations, "b.dcm", 4, 3, axial));
        REQUIRE_ERROR(readDicomSeries(twoOrientations.toStdString()), "two orientations");

        const QString twoSeries = folder("series");
        QVERIFY(makeSlice(twoSeries, "a.dcm", 4, 3, obliqueSlice(0, 2)));
        DicomSlice other = obliqueSlice(1, 2);
        other.series = "1.2.826.0.1.3680043.9.7777.1.3";
        QVERIFY(makeSlice(twoSeries, "b.dcm", 4, 3, other));
        REQUIRE_ERROR(readDicomSeries(twoSeries.toStdString()), "two series");

        const QString spacing = folder("spacing");
        QVERIFY(makeSlice(spacing, "a.dcm", 4, 3, obliqueSlice(0, 2)));
        DicomSlice finer = obliqueSlice(1, 2);
        finer.pixelSpacing = "0.4\\0.6";
        QVERIFY(makeSlice(spacing, "b.dcm", 4, 3, finer));
        REQUIRE_ERROR(readDicomSeries(spacing.toStdString()),
                      "b.dcm: has another pixel spacing than a.dcm (inconsistent spacing)");

        const QString truncated = folder("truncated");
        for (int k = 0; k < 3; ++k)
            QVERIFY(makeSlice(truncated, QString("s%1.dcm").arg(k), 4, 3, obliqueSlice(k, 2)));
        const std::string cut = (truncated + "/s1.dcm").toStdString();
        const std::string bytes = test::readFile(cut);
        writeFile(cut, bytes.substr(0, bytes.size() - 10));
        REQUIRE_ERROR(readDicomSeries(truncated.toStdString()), "s1.dcm: truncated data");

        const QString notDicom = folder("notdicom");
        QVERIFY(makeSlice(notDicom, "a.dcm", 4, 3, obliqueSlice(0, 2)));
        writeFile((notDicom + "/notes.txt").toStdString(), "not an image\n");
        REQUIRE_ERROR(readDicomSeries(notDicom.toStdString()), "notes.txt: is not a DICOM file");
    }

    void writersRoundTrip()
    {
        QTemporaryDir dir;
        Volume v;
        v.dims = {5, 4, 3};
        v.spacing = Eigen::Vector3d(0.5e-3, 0.75e-3, 1.25e-3);
        v.origin = Eigen::Vector3d(0.01, -0.02, 0.125);
        v.direction = kOblique;
        v.modality = "CT";
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 4; ++j)
                for (int i = 0; i < 5; ++i)
                    v.voxels.push_back(pattern(i, j, k));
        const auto same = [&](const Volume& r) {
            QCOMPARE(r.dims, v.dims);
            QVERIFY((r.spacing - v.spacing).norm() < 1e-9);
            QVERIFY((r.origin - v.origin).norm() < 1e-9);
            QVERIFY((r.direction - v.direction).norm() < 1e-6);
            QCOMPARE(r.voxels, v.voxels);
            QCOMPARE(r.modality, std::string("CT"));
        };
        for (bool gz : {true, false}) {
            const std::string path = dir.filePath(gz ? "v.nrrd" : "raw.nrrd").toStdString();
            QVERIFY(writeNrrd(v, path, gz).ok());
            auto r = readVolume(path);
            QVERIFY2(r.ok(), r.ok() ? "" : r.error().message().c_str());
            same(*r);
        }
        const std::string series = dir.filePath("dicom").toStdString();
        auto w = writeDicomSeries(v, series);
        QVERIFY2(w.ok(), w.ok() ? "" : w.error().message().c_str());
        auto r = readVolume(series);
        QVERIFY2(r.ok(), r.ok() ? "" : r.error().message().c_str());
        same(*r);
    }

    void badFilesAreRefused()
    {
        QTemporaryDir dir;
        const auto path = [&](const char* name) { return dir.filePath(name).toStdString(); };
        const std::string header = "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\n";
        writeFile(path("trunc.nrrd"), header + "encoding: raw\n\n" + patternBytes(4, 3, 2).substr(0, 40));
        REQUIRE_ERROR(readVolume(path("trunc.nrrd")), "trunc.nrrd: truncated data");
        writeFile(path("truncz.nrrd"), header + "encoding: gzip\n\n" + gzip(patternBytes(4, 3, 2)).substr(0, 20));
        REQUIRE_ERROR(readVolume(path("truncz.nrrd")), "truncz.nrrd: truncated data");
        writeFile(path("huge.nrrd"), "NRRD0004\ntype: short\ndimension: 3\nsizes: 2000 2000 "
                                     "1000\nendian: little\nencoding: raw\n\n");
        REQUIRE_ERROR(readVolume(path("huge.nrrd")), "huge.nrrd: the volume is 7629 MiB, larger than 2 GiB");
        writeFile(path("overflow.mha"),
                  "NDims = 3\nDimSize = 4294967296 4294967296 4294967296\nElementType = MET_SHORT\n"
                  "ElementDataFile = LOCAL\n");
        REQUIRE_ERROR(readVolume(path("overflow.mha")), "larger than 2 GiB");
        writeFile(path("type.nrrd"), "NRRD0004\ntype: block\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n\n");
        REQUIRE_ERROR(readVolume(path("type.nrrd")), "type.nrrd: field 'type': unknown type 'block'");
        writeFile(path("type.mha"),
                  "NDims = 3\nDimSize = 1 1 1\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n");
        REQUIRE_ERROR(readVolume(path("type.mha")), "unknown element type 'MET_LONG_LONG'");
        writeFile(path("shear.nrrd"),
                  "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 1 1 1\n"
                  "space directions: (1,0,0) (1,1,0) (0,0,1)\nendian: little\nencoding: raw\n\n\n\n");
        REQUIRE_ERROR(readVolume(path("shear.nrrd")), "not orthogonal");
        writeFile(path("noend.mha"), "NDims = 3\nDimSize = 1 1 1\nElementType = MET_SHORT\n");
        REQUIRE_ERROR(readVolume(path("noend.mha")), "no ElementDataFile");
        writeFile(path("missing.nhdr"), header + "encoding: raw\ndata file: nowhere.raw\n");
        REQUIRE_ERROR(readVolume(path("missing.nhdr")), "nowhere.raw: cannot be read");
        writeFile(path("image.png"), "PNG");
        REQUIRE_ERROR(readVolume(path("image.png")), "unknown volume format");
        writeFile(path("magic.nrrd"), "NRRD9\n");
        REQUIRE_ERROR(readVolume(path("magic.nrrd")), "not an NRRD file");
        REQUIRE_ERROR(readVolume(path("absent.nrrd")), "absent.nrrd: does not exist");
    }
};

QTEST_GUILESS_MAIN(TestImagingVolume)
#include "tst_imaging_volume.moc"
