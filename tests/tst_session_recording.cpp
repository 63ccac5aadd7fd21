// Session files: the block codec, a recording's round trip, time-range reads, a full disk
// turning into a visible fault, and the refusal of newer schemas, foreign and damaged files.
#include "core/rt/spsc_ring.hpp"
#include "core/session/recorder.hpp"
#include "core/session/replay_cursor.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_notes.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_schema.hpp"
#include "core/session/session_summary.hpp"
#include "core/session/sqlite_db.hpp"
#include "core/session/synthetic_session.hpp"
#include "core/session/tee_source.hpp"
#include "support/test_rings.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sqlite3.h>
#include <thread>

using namespace ns;

namespace {

bool sameWithinQuantum(const ControlSample& a, const ControlSample& b, std::string& why)
{
    for (const SampleChannel& ch : sampleChannels()) {
        const double x = ch.get(a), y = ch.get(b);
        if (std::isnan(x) && std::isnan(y)) continue;
        if (!(std::fabs(x - y) <= 0.5 * ch.quantum * (1 + 1e-9) + 1e-12 * std::fabs(x))) {
            why = std::string(ch.name) + ": " + std::to_string(x) + " vs " + std::to_string(y);
            return false;
        }
    }
    return true;
}

} // namespace

class TestSessionRecording : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string file(const char* name) const { return dir_.filePath(name).toStdString(); }

    // Records a synthetic procedure of `seconds` into path, accelerated.
    static RecorderStatus recordSynthetic(const std::string& path, double seconds, const std::string& notes = "notes")
    {
        SyntheticProcedure proc(SyntheticOptions{seconds, 1000, 7});
        SyntheticSource source(proc, 250);
        RecorderOptions o;
        o.path = path;
        o.rigName = "test rig";
        o.configJson = R"({"rig_name": "test rig", "slave": {"tilt_limit_deg": 25}})";
        o.operatorNotes = notes;
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        // The generator belongs to the recorder thread now: watch the recorder's atomic count.
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.setResult(proc.result());
        rec.stop();
        return rec.status();
    }

private slots:
    void channelsCoverEveryField()
    {
        ControlSample s;
        int i = 0;
        for (const SampleChannel& ch : sampleChannels())
            ch.set(s, ch.kind == ChannelKind::Integer ? (i++ % 5) + 1 : 0.25 * ++i);
        // Every field was reached by exactly one channel: none is left at its default.
        QVERIFY(s.time != 0 && s.masterJoint[3] != 0 && s.masterMu[2] != 0 && s.masterResidual != 0);
        QVERIFY(s.fkIterations != 0 && s.fkStatus != 0 && s.handlePosition != 0 && s.slaveMu[2] != 0);
        QVERIFY(s.slavePlateDistance != 0 && s.legLength[3] != 0 && s.legTarget[3] != 0 && s.needleDepth != 0);
        QVERIFY(s.needleDepthTarget != 0 && s.forceRaw != 0 && s.forceFiltered != 0 && s.handleForceCommand != 0);
        QVERIFY(s.masterTorqueCommand[3] != 0 && s.tipPosition[2] != 0 && s.mode != SafetyState::Off);
        QVERIFY(s.step != ProcedureStep::SetTargetAndEntry && s.clampFlags != 0 && s.periodError != 0 &&
                s.computeTime != 0);
        QVERIFY(s.teleopMode != 0);
        QCOMPARE(sampleChannels().size(), std::size_t(42));
    }

    void codecRoundTripIsWithinQuantum()
    {
        SyntheticProcedure proc(SyntheticOptions{20, 1000, 3});
        std::vector<ControlSample> in;
        for (int i = 0; i < 300; ++i)
            in.push_back(proc.next());
        in[17].forceRaw = std::numeric_limits<double>::quiet_NaN();
        in[18].tipPosition[1] = std::numeric_limits<double>::infinity();
        in[19].legTarget[2] = -1e30; // saturates
        in[20].clampFlags = 0xffff;
        std::vector<std::uint8_t> blob;
        encodeSampleBlock(in, blob);
        std::vector<ControlSample> out;
        std::string error;
        QVERIFY2(decodeSampleBlock(blob, out, error), error.c_str());
        QCOMPARE(out.size(), in.size());
        in[18].tipPosition[1] = std::numeric_limits<double>::quiet_NaN();
        in[19].legTarget[2] = out[19].legTarget[2];
        QVERIFY(out[19].legTarget[2] < -9e11);
        for (std::size_t i = 0; i < in.size(); ++i) {
            std::string why;
            QVERIFY2(sameWithinQuantum(in[i], out[i], why), (std::to_string(i) + " " + why).c_str());
        }
        QCOMPARE(out[20].clampFlags, std::uint16_t(0xffff));
        QCOMPARE(out[150].mode, in[150].mode);
        QVERIFY2(blob.size() < in.size() * 40, std::to_string(blob.size()).c_str());
    }

    void damagedBlockIsRefused()
    {
        SyntheticProcedure proc;
        std::vector<ControlSample> in;
        for (int i = 0; i < 100; ++i)
            in.push_back(proc.next());
        std::vector<std::uint8_t> blob;
        encodeSampleBlock(in, blob);
        std::vector<ControlSample> out;
        std::string error;
        auto bad = blob;
        bad[bad.size() / 2] ^= 0x5a;
        QVERIFY(!decodeSampleBlock(bad, out, error));
        QVERIFY2(error.find("damaged") != std::string::npos || error.find("inflate") != std::string::npos,
                 error.c_str());
        QVERIFY(out.empty());
        bad = blob;
        bad[3] = 9;
        QVERIFY(!decodeSampleBlock(bad, out, error));
        QVERIFY2(error.find("version 9") != std::string::npos, error.c_str());
        bad.assign(blob.begin(), blob.begin() + 5);
        QVERIFY(!decodeSampleBlock(bad, out, error));
    }

    void roundTripOfSamplesEventsConfigNotes()
    {
        const std::string path = file("round.nss");
        const RecorderStatus st = recordSynthetic(path, 5, "left kidney phantom; operator B.");
        QCOMPARE(st.state, RecorderState::Stopped);
        QCOMPARE(st.samplesWritten, std::uint64_t(5000));
        QCOMPARE(st.samplesDiscarded, std::uint64_t(0));

        SessionReader r = test::valueOf(SessionReader::open(path));
        const SessionInfo& info = r.info();
        QCOMPARE(info.sampleCount, std::uint64_t(5000));
        QCOMPARE(info.blockCount, std::uint64_t(50));
        QCOMPARE(info.softwareVersion, std::string(NEEDLESTEER_VERSION));
        QCOMPARE(info.rigName, std::string("test rig"));
        QCOMPARE(info.operatorNotes, std::string("left kidney phantom; operator B."));
        QCOMPARE(info.endState, std::string("closed"));
        QCOMPARE(info.schemaVersion, kSessionSchemaVersion);
        QVERIFY(info.startTimeUtc.size() == 20 && info.startTimeUtc.back() == 'Z');
        QVERIFY(info.plan.valid);
        QCOMPARE(info.plan.target[2], -0.040);
        QVERIFY(info.result.valid);
        QVERIFY(r.configJson().find("\"tilt_limit_deg\": 25") != std::string::npos);

        // The same generator gives the same procedure: compare every sample and event.
        SyntheticProcedure again(SyntheticOptions{5, 1000, 7});
        std::vector<ControlSample> expected;
        for (int i = 0; i < 5000; ++i)
            expected.push_back(again.next());
        const auto all = test::valueOf(r.samples(-1, 1e9));
        QCOMPARE(all.size(), expected.size());
        for (std::size_t i = 0; i < all.size(); ++i) {
            std::string why;
            QVERIFY2(sameWithinQuantum(expected[i], all[i], why), (std::to_string(i) + " " + why).c_str());
        }
        std::vector<SessionEvent> events(64);
        events.resize(again.popEvents(events));
        QCOMPARE(r.events().size(), events.size());
        QVERIFY(events.size() >= 15);
        for (std::size_t i = 0; i < events.size(); ++i) {
            QCOMPARE(r.events()[i].kind, events[i].kind);
            QCOMPARE(r.events()[i].time, events[i].time);
            QCOMPARE(std::string(r.events()[i].reason), std::string(events[i].reason));
            QCOMPARE(r.events()[i].value[0], events[i].value[0]);
        }
        QVERIFY(r.verify().empty());
        QCOMPARE(info.result.tipToTargetDistance, again.result().tipToTargetDistance);
    }

    void longNotesAndTheImageGuidanceRecords()
    {
        // A text longer than an event's reason: pieces of at most 119 bytes, joined back exactly
        // (a space inside a string kept; a long run without spaces cut where it fills the room).
        const std::string words = "reachable, 8.5 mm clear of vessel (segmented from the image); ";
        std::string text = "{\"check\":\"";
        for (int n = 0; n < 6; ++n)
            text += words;
        text += "\",\"run\":\"" + std::string(300, 'x') + "\",\"n\":1}";
        const std::vector<std::string> pieces = notePieces(kImagePlanNote, text);
        QVERIFY(pieces.size() >= 6);
        std::vector<SessionEvent> events;
        const auto add = [&events](double time, const std::vector<std::string>& ps) {
            for (const std::string& piece : ps) {
                QVERIFY(piece.size() <= sizeof(SessionEvent::reason) - 1);
                SessionEvent e;
                e.time = time;
                e.kind = SessionEventKind::Note;
                e.setReason(piece.c_str());
                events.push_back(e);
            }
        };
        add(1.0, pieces);
        QCOMPARE(pieces[0].rfind(kImagePlanNote, 0), std::size_t(0));
        QCOMPARE(pieces[1].rfind(std::string(kImagePlanNote) + "... ", 0), std::size_t(0));
        const std::vector<JoinedNote> joined = joinedNotes(events, kImagePlanNote);
        QCOMPARE(joined.size(), std::size_t(1));
        QCOMPARE(joined[0].text, text);
        QCOMPARE(joined[0].time, 1.0);
        QCOMPARE(notePieces("p ", ""), std::vector<std::string>{"p "});

        // The plan and the registration it was made under (the latest before it), not a later one.
        events.clear();
        add(2.0, notePieces(kImageRegistrationNote, "{\"source\":\"fiducials\",\"fre_mm\":0.25}"));
        add(3.0, notePieces(kImageRegistrationNote, "{\"source\":\"fiducials\",\"fre_mm\":0.12}"));
        SessionEvent other;
        other.time = 3.5;
        other.kind = SessionEventKind::Note;
        other.setReason("navigation link #1 POINT held");
        events.push_back(other);
        add(4.0, notePieces(kImagePlanNote, "{\"reachable\":false,\"check\":\"tilt\"}"));
        add(5.0, notePieces(kImagePlanNote, "{\"reachable\":true,\"min_clearance_mm\":8.5}"));
        add(6.0, notePieces(kImageRegistrationNote, "{\"source\":\"the phantom's known placement\"}"));
        ImageGuidanceRecord r = imageGuidanceOf(events);
        QCOMPARE(r.plans, 2);
        QVERIFY(r.plan && r.registration);
        QCOMPARE(r.planTime, 5.0);
        QCOMPARE((*r.plan)["min_clearance_mm"].get<double>(), 8.5);
        QCOMPARE(r.registrationTime, 3.0);
        QCOMPARE((*r.registration)["fre_mm"].get<double>(), 0.12);
        QVERIFY(r.problems.empty());
        // No plan: the latest registration; a record that does not parse is named, not used.
        events.erase(events.begin() + 3, events.begin() + 5);
        add(7.0, notePieces(kImageRegistrationNote, "{\"cut"));
        r = imageGuidanceOf(events);
        QVERIFY(!r.plan);
        QCOMPARE(r.plans, 0);
        QCOMPARE(r.registrationTime, 6.0);
        QCOMPARE(r.problems.size(), std::size_t(1));
        QVERIFY2(r.problems[0].find("image registration at 7 s") != std::string::npos, r.problems[0].c_str());
    }

    void samplesByTimeRange()
    {
        const std::string path = file("range.nss");
        recordSynthetic(path, 3);
        SessionReader r = test::valueOf(SessionReader::open(path));
        const auto part = test::valueOf(r.samples(1.2345, 1.5));
        QVERIFY(part.size() >= 260 && part.size() <= 266);
        QVERIFY(part.front().time >= 1.2345 && part.back().time <= 1.5);
        for (std::size_t i = 1; i < part.size(); ++i)
            QVERIFY(part[i].time > part[i - 1].time);
        QVERIFY(test::valueOf(r.samples(5, 6)).empty());
        QCOMPARE(r.blockAt(0.5), std::size_t(4));
        QCOMPARE(r.blockAt(-1), std::size_t(0));
    }

    void notesAndEventsFromOtherThreads()
    {
        const std::string path = file("notes.nss");
        auto rings = std::make_unique<test::TestRings<>>();
        RecorderOptions o;
        o.path = path;
        o.configJson = "{}";
        Recorder rec(o, *rings, rings.get());
        test::require(rec.start());
        SyntheticProcedure proc(SyntheticOptions{1, 1000, 1});
        for (int i = 0; i < 300; ++i)
            QVERIFY(rings->samples.push(proc.next()));
        SessionEvent e;
        e.time = 0.2;
        e.kind = SessionEventKind::Note;
        e.setReason("operator note: bleeding checked");
        rec.addEvent(e);
        rec.setOperatorNotes("changed later");
        rec.setResult(SessionResult{true, true, 0.0012, 0.039});
        rec.stop();
        QCOMPARE(rec.status().samplesWritten, std::uint64_t(300));
        SessionReader r = test::valueOf(SessionReader::open(path));
        QCOMPARE(r.info().operatorNotes, std::string("changed later"));
        QVERIFY(r.info().result.targetReached);
        QCOMPARE(r.info().result.tipToTargetDistance, 0.0012);
        QVERIFY(!r.events().empty());
        QCOMPARE(std::string(r.events().back().reason), std::string("operator note: bleeding checked"));
        QCOMPARE(r.info().sampleCount, std::uint64_t(300));
    }

    void teeGivesADisplayCopyThatMayDropWhileTheRecorderKeepsAll()
    {
        // The console's arrangement: the recorder drains the loop's rings through tees that leave
        // a copy in display rings; nobody drains the display here (a stalled GUI).
        const std::string path = file("tee.nss");
        auto rings = std::make_unique<test::TestRings<16384>>();
        auto display = std::make_unique<SpscRing<ControlSample, 256>>();
        auto displayEvents = std::make_unique<SpscRing<SessionEvent, 4>>();
        test::TestRings<16384>& loop = *rings;
        TeeSampleSource<SpscRing<ControlSample, 256>> tee(static_cast<SampleSource&>(loop), *display);
        TeeEventSource<SpscRing<SessionEvent, 4>> teeEvents(static_cast<EventSource&>(loop), *displayEvents);
        RecorderOptions o;
        o.path = path;
        o.configJson = "{}";
        Recorder rec(o, tee, &teeEvents);
        test::require(rec.start());
        SyntheticProcedure proc(SyntheticOptions{6, 1000, 2});
        std::vector<ControlSample> pushed;
        std::array<SessionEvent, 16> ev;
        std::size_t events = 0;
        while (!proc.done()) {
            pushed.push_back(proc.next());
            QVERIFY(rings->samples.push(pushed.back()));
            for (std::size_t n = proc.popEvents(ev), i = 0; i < n; ++i, ++events)
                QVERIFY(rings->events.push(ev[i]));
        }
        rec.stop();
        const RecorderStatus st = rec.status();
        QCOMPARE(st.samplesWritten, std::uint64_t(pushed.size()));
        QCOMPARE(st.eventsWritten, std::uint64_t(events));
        QCOMPARE(st.sourceOverflows, std::uint64_t(0));
        QVERIFY(events > 4);
        // The display kept the oldest copies it had room for and counted the rest.
        QCOMPARE(tee.copyDropped(), std::uint64_t(pushed.size() - 256));
        QCOMPARE(teeEvents.copyDropped(), std::uint64_t(events - 4));
        std::array<ControlSample, 300> copies;
        QCOMPARE(display->popBatch(copies.data(), copies.size()), std::size_t(256));
        for (std::size_t i = 0; i < 256; ++i)
            QCOMPARE(copies[i].time, pushed[i].time);
        SessionReader r = test::valueOf(SessionReader::open(path));
        QCOMPARE(r.info().sampleCount, std::uint64_t(pushed.size()));
    }

    void fullDiskIsAVisibleFaultAndProducerGoesOn()
    {
        const std::string path = file("full.nss");
        auto rings = std::make_unique<test::TestRings<16384>>();
        RecorderOptions o;
        o.path = path;
        o.configJson = std::string(2000, ' ') + "{}";
        o.maxPageCount = 24; // ~96 kB: a few dozen blocks, then SQLITE_FULL
        o.zlibLevel = 1;
        Recorder rec(o, *rings, rings.get());
        test::require(rec.start());
        QCOMPARE(rec.state(), RecorderState::Recording);
        SyntheticProcedure proc(SyntheticOptions{30, 1000, 5});
        constexpr int kTotal = 20000;
        int pushed = 0;
        for (int i = 0; i < kTotal; ++i) {
            if (rings->samples.push(proc.next())) ++pushed;
            if (i % 20 == 19) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        rec.stop();
        const RecorderStatus st = rec.status();
        QCOMPARE(pushed, kTotal);
        QCOMPARE(rings->samples.overflowCount(), std::uint64_t(0));
        QCOMPARE(st.state, RecorderState::Fault);
        QVERIFY2(st.message.find("SQLITE_FULL") != std::string::npos, st.message.c_str());
        QVERIFY2(st.message.find("full") != std::string::npos &&
                     st.message.find("recording stopped") != std::string::npos,
                 st.message.c_str());
        QVERIFY(st.samplesWritten > 0);
        QVERIFY(st.samplesDiscarded > 0);
        QCOMPARE(st.samplesWritten + st.samplesDiscarded, std::uint64_t(kTotal));
        // What was committed before the fault is readable and continuous.
        SessionReader r = test::valueOf(SessionReader::open(path));
        QCOMPARE(r.info().sampleCount, st.samplesWritten);
        QCOMPARE(r.info().endState, std::string("recording"));
        const auto all = test::valueOf(r.samples(-1, 1e9));
        for (std::size_t i = 1; i < all.size(); ++i)
            QVERIFY(all[i].time - all[i - 1].time < 0.0011 + 0.005);
    }

    void newerSchemaIsRefused()
    {
        const std::string path = file("newer.nss");
        recordSynthetic(path, 1);
        {
            sql::Db db;
            QCOMPARE(db.open(path, SQLITE_OPEN_READWRITE), SQLITE_OK);
            QCOMPARE(db.exec("PRAGMA user_version=2; UPDATE meta SET value='2' WHERE key='schema_version'"), SQLITE_OK);
        }
        const std::string msg = test::errorText(SessionReader::open(path));
        QVERIFY2(msg.find("schema version 2") != std::string::npos && msg.find("newer") != std::string::npos,
                 msg.c_str());
        QVERIFY2(msg.find(path) != std::string::npos, msg.c_str());
    }

    void damagedBlockIsTheErrorOfEveryReadThatMeetsIt()
    {
        // A file that opens (its index is sound) with one block whose data does not inflate: each
        // read that reaches the block returns the reader's Error naming the file and the block;
        // the cursor shows nothing there and says why, and reads the sound blocks around it.
        const std::string path = file("damaged-block.nss");
        recordSynthetic(path, 1);
        std::int64_t damagedId = 0;
        {
            sql::Db db;
            QCOMPARE(db.open(path, SQLITE_OPEN_READWRITE), SQLITE_OK);
            damagedId = db.queryInt("SELECT id FROM sample_blocks ORDER BY id LIMIT 1 OFFSET 4");
            QCOMPARE(db.exec("UPDATE sample_blocks SET data = x'4e5342010400000000000000' WHERE id = " +
                             std::to_string(damagedId)),
                     SQLITE_OK);
        }
        const SessionReader r = test::valueOf(SessionReader::open(path));
        const std::string block = path + ": damaged session file: sample block " + std::to_string(damagedId) + ": ";
        QVERIFY(r.blocks().size() > 6);
        std::vector<ControlSample> out(3);
        const Status read = r.readBlock(4, out);
        QVERIFY(!read);
        QVERIFY2(read.error().message().rfind(block, 0) == 0, read.error().message().c_str());
        QCOMPARE(read.error().what, path);
        QCOMPARE(out.size(), std::size_t(3)); // nothing appended
        NS_VERIFY_OK(r.readBlock(5, out));
        QCOMPARE(out.size(), std::size_t(3) + r.blocks()[5].count);
        QCOMPARE(test::errorText(r.readBlock(r.blocks().size(), out)),
                 path + ": sample block index " + std::to_string(r.blocks().size()) + " out of range");

        std::size_t blocksSeen = 0;
        const Status all = r.forEachBlock([&](std::span<const ControlSample>) { ++blocksSeen; });
        QCOMPARE(all.error().message(), read.error().message());
        QCOMPARE(blocksSeen, std::size_t(4)); // stopped at the damaged block
        const double inDamaged = 0.5 * (r.blocks()[4].tStart + r.blocks()[4].tEnd);
        QCOMPARE(test::errorText(r.samples(r.blocks()[3].tStart, inDamaged)), read.error().message());
        NS_VERIFY_OK(r.samples(r.blocks()[0].tStart, r.blocks()[3].tEnd));
        QVERIFY(test::errorText(summarizeSession(r)) == read.error().message());
        QVERIFY(r.verify().find(read.error().message()) != std::string::npos);

        ReplayCursor cursor(r);
        NS_VERIFY_OK(cursor.blockStatus());
        cursor.seek(inDamaged);
        QCOMPARE(cursor.blockStatus().error().message(), read.error().message());
        QCOMPARE(cursor.current().time, 0.0); // the neutral sample: nothing from the damaged block
        cursor.seek(r.blocks()[6].tStart);
        NS_VERIFY_OK(cursor.blockStatus());
        QVERIFY(std::abs(cursor.current().time - r.blocks()[6].tStart) < 1e-6);
    }

    void recorderStartedTwiceSaysSo()
    {
        const std::string path = file("twice.nss");
        SyntheticProcedure proc(SyntheticOptions{0.05, 1000, 7});
        SyntheticSource source(proc, 250);
        RecorderOptions o;
        o.path = path;
        Recorder rec(o, source, &source);
        NS_VERIFY_OK(rec.start());
        QCOMPARE(test::errorText(rec.start()), std::string("recorder already started"));
        rec.stop();
        QCOMPARE(rec.state(), RecorderState::Stopped);
    }

    void garbageAndForeignFilesAreRefused()
    {
        const std::string garbage = file("garbage.nss");
        {
            std::ofstream out(garbage, std::ios::binary);
            std::uint32_t x = 12345;
            for (int i = 0; i < 4096; ++i) {
                x = x * 1664525u + 1013904223u;
                out.put(static_cast<char>(x >> 24));
            }
        }
        std::string msg = test::errorText(SessionReader::open(garbage));
        QVERIFY2(msg.find("not a NeedleSteer session file") != std::string::npos, msg.c_str());

        const std::string foreign = file("foreign.db");
        {
            sql::Db db;
            QCOMPARE(db.open(foreign, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE), SQLITE_OK);
            QCOMPARE(db.exec("CREATE TABLE t(x); INSERT INTO t VALUES(1)"), SQLITE_OK);
        }
        msg = test::errorText(SessionReader::open(foreign));
        QVERIFY2(msg.find("application id") != std::string::npos, msg.c_str());

        msg = test::errorText(SessionReader::open(file("absent.nss")));
        QVERIFY2(msg.find("no such session file") != std::string::npos, msg.c_str());

        // A session cut in half: refused at open, or its damage reported by verify().
        const std::string cut = file("cut.nss");
        recordSynthetic(cut, 10);
        const auto size = std::filesystem::file_size(cut);
        std::filesystem::resize_file(cut, size / 2);
        bool refused = false;
        if (const Result<SessionReader> r = SessionReader::open(cut); r) {
            refused = !r->verify().empty();
        } else {
            refused = r.error().message().find("damaged") != std::string::npos;
            QVERIFY2(refused, r.error().message().c_str());
        }
        QVERIFY(refused);
    }

    void existingFileIsNotOverwritten()
    {
        const std::string path = file("exists.nss");
        recordSynthetic(path, 1);
        SyntheticProcedure proc;
        SyntheticSource source(proc);
        RecorderOptions o;
        o.path = path;
        Recorder rec(o, source, &source);
        const std::string msg = test::errorText(rec.start());
        QVERIFY2(msg.find("refusing to overwrite") != std::string::npos, msg.c_str());
        QCOMPARE(rec.state(), RecorderState::Idle);
        QCOMPARE(test::valueOf(SessionReader::open(path)).info().sampleCount, std::uint64_t(1000));
    }
};

QTEST_GUILESS_MAIN(TestSessionRecording)
#include "tst_session_recording.moc"
