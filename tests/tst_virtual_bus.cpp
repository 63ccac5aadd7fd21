// The in-process CAN bus: delivery order, no loop-back, filters, the bit-rate model (wire time,
// latency, queueing behind a busy wire), drop/delay/corrupt hooks, bus-off with error frames and
// recovery, queue overflows counted, frames refused as a controller would.
#include "hardware/can/virtual_bus.hpp"

#include <QtTest>
#include <atomic>
#include <linux/can/error.h>
#include <thread>

using namespace ns::can;

namespace {
CanFrame frameWith(std::uint32_t id, std::uint8_t len, std::uint8_t fill = 0)
{
    CanFrame f;
    f.id = id;
    f.len = len;
    for (int i = 0; i < len; ++i)
        f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(fill + i);
    return f;
}
int drain(VirtualEndpoint& ep, std::vector<CanFrame>* out = nullptr)
{
    int n = 0;
    CanFrame f;
    while (ep.receive(f)) {
        ++n;
        if (out) out->push_back(f);
    }
    return n;
}
} // namespace

class TestVirtualBus : public QObject {
    Q_OBJECT
private slots:
    void deliversInSendOrderToEveryOtherEndpoint()
    {
        auto bus = VirtualBus::create("t");
        auto a = bus->connect("a"), b = bus->connect("b"), c = bus->connect("c");
        for (std::uint32_t i = 0; i < 200; ++i)
            QCOMPARE(a->send(frameWith(0x100 + (i % 0x500), 2, static_cast<std::uint8_t>(i))), SendResult::Ok);
        b->send(frameWith(0x7FF, 0));
        std::vector<CanFrame> atB, atC, atA;
        QCOMPARE(drain(*b, &atB), 200); // not its own 0x7FF
        QCOMPARE(drain(*c, &atC), 201);
        QCOMPARE(drain(*a, &atA), 1); // only b's frame: no loop-back to the sender
        QCOMPARE(atA[0].id, 0x7FFu);
        for (std::uint32_t i = 0; i < 200; ++i) {
            QCOMPARE(atB[i].id, 0x100 + (i % 0x500));
            QCOMPARE(atB[i].data[0], static_cast<std::uint8_t>(i));
            QVERIFY(atB[i] == atC[i]);
        }
        QCOMPARE(atC[200].id, 0x7FFu);
        QCOMPARE(a->stats().txFrames, 200u);
        QCOMPARE(c->stats().rxFrames, 201u);
        QCOMPARE(bus->framesCarried(), 201u);
    }

    void filtersAsSocketCan()
    {
        auto bus = VirtualBus::create("t");
        auto tx = bus->connect("tx"), tpdoOnly = bus->connect("tpdo"), notHeartbeat = bus->connect("nohb");
        const CanFilter tpdo[] = {{0x180, 0x780, false}};
        tpdoOnly->setFilters(tpdo);
        const CanFilter inv[] = {{0x700, 0x780, true}};
        notHeartbeat->setFilters(inv);
        for (std::uint32_t id : {0x191u, 0x711u, 0x211u, 0x1A5u, 0x080u})
            tx->send(frameWith(id, 1));
        std::vector<CanFrame> got;
        QCOMPARE(drain(*tpdoOnly, &got), 2);
        QCOMPARE(got[0].id, 0x191u);
        QCOMPARE(got[1].id, 0x1A5u);
        QCOMPARE(tpdoOnly->stats().filteredOut, 3u);
        got.clear();
        QCOMPARE(drain(*notHeartbeat, &got), 4);
        for (const auto& f : got)
            QVERIFY(f.id != 0x711u);
        // An empty list receives everything again.
        tpdoOnly->setFilters({});
        tx->send(frameWith(0x711, 1));
        QCOMPARE(drain(*tpdoOnly), 1);
    }

    void wireTimeOfClassicAndFdFrames()
    {
        BitTiming t{true, 1e6, 5e6};
        // Classic, 11-bit id, by hand: 47 fixed bits + 8n data + worst-case stuff bits
        // floor((34 + 8n - 1) / 4) over SOF..CRC. 0 bytes: 47 + 8 = 55 bits; 8 bytes: 47 + 64 + 24 = 135.
        QCOMPARE(frameWireTimeNs(frameWith(0x080, 0), t), 55'000);
        QCOMPARE(frameWireTimeNs(frameWith(0x181, 8), t), 135'000);
        // 6 bytes (a PDO): 47 + 48 + 20 = 115 bits: the "about 0.11 ms" of CAN_PROTOCOL.md.
        QCOMPARE(frameWireTimeNs(frameWith(0x181, 6), t), 115'000);
        // A remote frame has no data field: as 0 bytes.
        CanFrame rtr = frameWith(0x181, 8);
        rtr.rtr = true;
        QCOMPARE(frameWireTimeNs(rtr, t), 55'000);
        // 29-bit id: 67 + 64 + floor((54 + 64 - 1) / 4) = 29 -> 160 bits.
        CanFrame ext = frameWith(0x1234567, 8);
        ext.extended = true;
        QCOMPARE(frameWireTimeNs(ext, t), 160'000);
        // CAN FD, 6 bytes with BRS: 17 arbitration bits + 4 stuff + 13 tail at 1 Mbit/s = 34 us;
        // the data phase as bus_load.cpp counts it (ESI, DLC, data, dynamic stuff bits past the arbitration
        // field, stuff count, 17-bit CRC, fixed stuff bits) = 93 bits at 5 Mbit/s = 18.6 us.
        CanFrame fd = frameWith(0x181, 6);
        fd.fd = fd.brs = true;
        QCOMPARE(frameWireTimeNs(fd, t), 52'600);
        fd.brs = false; // whole frame at 1 Mbit/s: 34 + 93 = 127 us
        QCOMPARE(frameWireTimeNs(fd, t), 127'000);
        QCOMPARE(frameWireTimeNs(fd, BitTiming{}), 0); // no model: no wire time
    }

    void latencyAndQueueingFollowTheWire()
    {
        auto clock = std::make_shared<ManualClock>();
        clock->set(1'000'000);
        auto bus = VirtualBus::create("t", BitTiming{true, 1e6, 5e6}, clock);
        auto a = bus->connect("a"), b = bus->connect("b");
        a->send(frameWith(0x181, 8)); // 135 us
        a->send(frameWith(0x182, 8)); // queued behind it: done at 270 us
        CanFrame f;
        clock->set(1'000'000 + 134'999);
        QVERIFY(!b->receive(f));
        clock->set(1'000'000 + 135'000);
        QVERIFY(b->receive(f));
        QCOMPARE(f.id, 0x181u);
        QCOMPARE(f.timestampNs, 1'135'000);
        QVERIFY(!b->receive(f));
        clock->set(1'000'000 + 270'000);
        QVERIFY(b->receive(f));
        QCOMPARE(f.id, 0x182u);
        QCOMPARE(f.timestampNs, 1'270'000);
        QCOMPARE(bus->busyNs(), 270'000);
        // An idle wire: the next frame starts when it is sent, not when the last one ended.
        clock->set(5'000'000);
        a->send(frameWith(0x183, 0));
        clock->advance(55'000);
        QVERIFY(b->receive(f));
        QCOMPARE(f.timestampNs, 5'055'000);
        QCOMPARE(bus->busyNs(), 325'000);
    }

    void dropProbabilityIsSeededAndCounted()
    {
        auto bus = VirtualBus::create("t");
        auto a = bus->connect("a"), b = bus->connect("b");
        bus->setDropProbability(1.0);
        for (int i = 0; i < 10; ++i)
            QCOMPARE(a->send(frameWith(0x100, 1)), SendResult::Ok); // the sender cannot tell
        QCOMPARE(drain(*b), 0);
        QCOMPARE(bus->framesDropped(), 10u);
        auto run = [&](std::uint32_t seed) {
            bus->setDropProbability(0.3, seed);
            for (int i = 0; i < 1000; ++i)
                a->send(frameWith(0x100, 1, static_cast<std::uint8_t>(i)));
            return drain(*b);
        };
        const int first = run(7), again = run(7);
        QCOMPARE(first, again); // same seed, same losses
        QVERIFY2(first > 620 && first < 780, std::to_string(first).c_str());
        bus->setDropProbability(0.0);
        a->send(frameWith(0x100, 1));
        QCOMPARE(drain(*b), 1);
    }

    void extraDelayAndPerFrameHookDelay()
    {
        auto clock = std::make_shared<ManualClock>();
        auto bus = VirtualBus::create("t", BitTiming{}, clock);
        auto a = bus->connect("a"), b = bus->connect("b");
        bus->setExtraDelay(2'000'000);
        a->send(frameWith(0x181, 1));
        CanFrame f;
        clock->advance(1'999'999);
        QVERIFY(!b->receive(f));
        clock->advance(1);
        QVERIFY(b->receive(f));
        QCOMPARE(f.timestampNs, 2'000'000);
        bus->setExtraDelay(0);
        // Delay only heartbeats by 5 ms: a later PDO overtakes the delayed heartbeat.
        bus->setFaultHook([](const CanFrame& fr) {
            FaultDecision d;
            if ((fr.id & 0x780) == 0x700) d.extraDelayNs = 5'000'000;
            return d;
        });
        a->send(frameWith(0x711, 1));
        a->send(frameWith(0x191, 6));
        QVERIFY(b->receive(f));
        QCOMPARE(f.id, 0x191u);
        QVERIFY(!b->receive(f));
        clock->advance(5'000'000);
        QVERIFY(b->receive(f));
        QCOMPARE(f.id, 0x711u);
    }

    void corruptAndDropHooks()
    {
        auto bus = VirtualBus::create("t");
        auto a = bus->connect("a"), b = bus->connect("b");
        bus->setCorruptor([](CanFrame& f) {
            f.data[0] ^= 0xFF;
            f.len = 3; // a wrong DLC as a broken node would send
        });
        bus->setFaultHook([](const CanFrame& f) {
            FaultDecision d;
            d.corrupt = f.id == 0x191;
            d.drop = f.id == 0x192;
            return d;
        });
        a->send(frameWith(0x191, 6, 0x10));
        a->send(frameWith(0x192, 6));
        a->send(frameWith(0x193, 6, 0x10));
        std::vector<CanFrame> got;
        QCOMPARE(drain(*b, &got), 2);
        QCOMPARE(got[0].id, 0x191u);
        QCOMPARE(got[0].len, 3);
        QCOMPARE(got[0].data[0], 0xEF);
        QCOMPARE(got[1].id, 0x193u);
        QCOMPARE(got[1].data[0], 0x10);
        QCOMPARE(bus->framesDropped(), 1u);
    }

    void busOffErrorFramesAndRecovery()
    {
        auto clock = std::make_shared<ManualClock>();
        auto bus = VirtualBus::create("t", BitTiming{true, 1e6, 5e6}, clock);
        auto a = bus->connect("a"), listener = bus->connect("listener"), deaf = bus->connect("deaf");
        listener->setErrorMask(CAN_ERR_BUSOFF | CAN_ERR_RESTARTED);
        a->send(frameWith(0x181, 8)); // on the wire when the bus goes off: lost
        bus->setBusOff(true);
        QVERIFY(bus->busOff());
        QCOMPARE(a->send(frameWith(0x182, 1)), SendResult::BusOff);
        QCOMPARE(a->stats().txDropped, 1u);
        QCOMPARE(a->stats().state, BusState::BusOff);
        QCOMPARE(listener->stats().busOffEvents, 1u);
        clock->advance(1'000'000);
        std::vector<CanFrame> got;
        QCOMPARE(drain(*listener, &got), 1);
        QVERIFY(got[0].error);
        QVERIFY(got[0].id & CAN_ERR_BUSOFF);
        QCOMPARE(listener->stats().errorFrames, 1u);
        QCOMPARE(drain(*deaf), 0); // no error mask: no error frames, and the lost frame never came
        bus->setBusOff(false);
        got.clear();
        QCOMPARE(drain(*listener, &got), 1);
        QVERIFY(got[0].error && (got[0].id & CAN_ERR_RESTARTED));
        QCOMPARE(a->stats().state, BusState::ErrorActive);
        QCOMPARE(a->send(frameWith(0x183, 1)), SendResult::Ok);
        clock->advance(1'000'000);
        got.clear();
        QCOMPARE(drain(*deaf, &got), 1);
        QCOMPARE(got[0].id, 0x183u);
        // Endpoints that join a bus-off bus start in bus-off.
        bus->setBusOff(true);
        auto late = bus->connect("late");
        QCOMPARE(late->stats().state, BusState::BusOff);
    }

    void queueOverflowsAreCounted()
    {
        auto clock = std::make_shared<ManualClock>();
        // Receive queue of 8: the 9th and 10th frame are dropped at the receiver and counted.
        auto bus = VirtualBus::create("t", BitTiming{}, clock, 8);
        auto a = bus->connect("a"), b = bus->connect("b");
        for (int i = 0; i < 10; ++i)
            QCOMPARE(a->send(frameWith(0x100, 1, static_cast<std::uint8_t>(i))), SendResult::Ok);
        std::vector<CanFrame> got;
        QCOMPARE(drain(*b, &got), 8);
        QCOMPARE(b->stats().rxDropped, 2u);
        QCOMPARE(got.back().data[0], 7); // the oldest kept, the newest dropped
        // Transmit side: with a modelled wire and a stopped clock frames pile up in flight.
        auto slow = VirtualBus::create("s", BitTiming{true, 1e6, 5e6}, clock, 4);
        auto c = slow->connect("c"), d = slow->connect("d");
        for (int i = 0; i < 4; ++i)
            QCOMPARE(c->send(frameWith(0x100, 8)), SendResult::Ok);
        QCOMPARE(c->send(frameWith(0x100, 8)), SendResult::WouldBlock);
        QCOMPARE(c->stats().txDropped, 1u);
        QCOMPARE(c->stats().txFrames, 4u);
        clock->advance(10'000'000);
        QCOMPARE(drain(*d), 4);
        QCOMPARE(c->send(frameWith(0x100, 8)), SendResult::Ok);
    }

    void refusesWhatAControllerWouldNotSend()
    {
        auto bus = VirtualBus::create("t");
        auto classicBus = VirtualBus::create("c", BitTiming{false, 1e6, 1e6, false});
        auto a = bus->connect("a"), b = bus->connect("b"), k = classicBus->connect("k");
        CanFrame f = frameWith(0x100, 8);
        f.len = 9;
        QCOMPARE(a->send(f), SendResult::Invalid); // 9 bytes without FD
        f.fd = true;
        QCOMPARE(a->send(f), SendResult::Invalid); // 9 is not an FD length
        f.len = 12;
        QCOMPARE(a->send(f), SendResult::Ok);
        QCOMPARE(k->send(f), SendResult::Invalid); // FD on a classic bus
        CanFrame e = frameWith(CAN_ERR_BUSOFF, 8);
        e.error = true;
        QCOMPARE(a->send(e), SendResult::Invalid);
        QCOMPARE(a->send(frameWith(0x800, 0)), SendResult::Invalid); // not an 11-bit id
        CanFrame brs = frameWith(0x100, 1);
        brs.brs = true;
        QCOMPARE(a->send(brs), SendResult::Invalid);
        QCOMPARE(drain(*b), 1);
        QCOMPARE(a->stats().txDropped, 5u);
        QCOMPARE(k->stats().txDropped, 1u);
    }

    void framesInFlightSurviveTheirSender()
    {
        auto clock = std::make_shared<ManualClock>();
        auto bus = VirtualBus::create("t", BitTiming{true, 1e6, 5e6}, clock);
        auto b = bus->connect("b");
        {
            auto a = bus->connect("a");
            a->send(frameWith(0x181, 8));
        }
        auto c = bus->connect("c"); // may reuse a's address: must still receive a's frame
        clock->advance(1'000'000);
        QCOMPARE(drain(*b), 1);
        QCOMPARE(drain(*c), 1);
    }

    void concurrentSendersAndReceivers()
    {
        auto bus = VirtualBus::create("t", BitTiming{}, nullptr, 1 << 14);
        auto a = bus->connect("a"), b = bus->connect("b"), r = bus->connect("r");
        constexpr int kPerSender = 2000;
        std::atomic<int> received{0};
        std::atomic<bool> done{false};
        std::thread reader([&] {
            CanFrame f;
            while (!done.load() || received.load() < 2 * kPerSender) {
                if (r->receive(f)) received.fetch_add(1);
                if (done.load() && r->stats().rxDropped > 0) break;
            }
        });
        auto sender = [&](VirtualEndpoint* ep, std::uint32_t id) {
            for (int i = 0; i < kPerSender; ++i)
                while (ep->send(frameWith(id, 2)) != SendResult::Ok)
                    std::this_thread::yield();
        };
        std::thread s1(sender, a.get(), 0x101), s2(sender, b.get(), 0x102);
        s1.join();
        s2.join();
        done = true;
        reader.join();
        QCOMPARE(received.load() + static_cast<int>(r->stats().rxDropped), 2 * kPerSender);
        QCOMPARE(r->stats().rxDropped, 0u);
    }
};

QTEST_GUILESS_MAIN(TestVirtualBus)
#include "tst_virtual_bus.moc"
