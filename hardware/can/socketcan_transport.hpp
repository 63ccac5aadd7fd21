#pragma once
// The real bus: a raw PF_CAN socket (SocketCAN) bound to one interface, non-blocking,
// classic and CAN FD frames, kernel filters, error frames and kernel receive timestamps.
#include "core/text/result.hpp"
#include "hardware/can/can_clock.hpp"
#include "hardware/can/transport.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace ns::can {

struct SocketCanOptions {
    /// Enable CAN FD (CAN_RAW_FD_FRAMES); the interface must be FD capable (MTU 72).
    bool fd = false;
    /// Also receive the frames this socket sent (CAN_RAW_RECV_OWN_MSGS); off as on a real node.
    bool receiveOwn = false;
    /// Requested socket receive buffer in bytes (SO_RCVBUF); 0 keeps the kernel default.
    int receiveBufferBytes = 0;
};

/// A raw SocketCAN socket. Not thread-safe: send/receive/stats from one (the control) thread.
///
/// Receive timestamps: the kernel's SO_TIMESTAMP stamp (taken when the frame reached the
/// socket, microseconds, CLOCK_REALTIME) converted to CLOCK_MONOTONIC, so frames compare with
/// the control loop's clock. Error frames: the socket always subscribes to the bus-state classes
/// (err::kStateClasses) to keep stats().state and busOffEvents up to date, and delivers to the
/// caller only the classes of setErrorMask(). Kernel receive-queue drops (SO_RXQ_OVFL) are
/// reported as rxDropped.
class SocketCanTransport final : public CanTransport {
public:
    SocketCanTransport() = default;
    ~SocketCanTransport() override;
    SocketCanTransport(const SocketCanTransport&) = delete;
    SocketCanTransport& operator=(const SocketCanTransport&) = delete;

    /// Opens and binds the socket, or an Error whose `what` is "CAN interface 'can7'" and whose
    /// `why` says what went wrong: "this kernel has no SocketCAN support (socket(PF_CAN) failed:
    /// EAFNOSUPPORT)", "not found", "not a CAN interface", "down (bring it up: ip link set can0
    /// up)", "not CAN FD capable (MTU 16); open it without fd or ...".
    /// Not real-time (edge code). Re-opening closes the previous socket first.
    Status open(const std::string& interface, const SocketCanOptions& options = {});
    void close();
    bool isOpen() const { return fd_ >= 0; }
    bool fdEnabled() const { return options_.fd; }

    /// Real-time safe. A frame with `error` set goes out with CAN_ERR_FLAG (the kernel accepts it
    /// from a raw socket and vcan loops it back: fault injection in tests). FD frames need fd.
    SendResult send(const CanFrame& frame) override;
    /// Real-time safe (no allocation); see the class comment for timestamps and error frames.
    bool receive(CanFrame& frame) override;
    /// More than CAN_RAW_FILTER_MAX (512) filters, or a kernel refusal, is reported by lastError().
    void setFilters(std::span<const CanFilter> filters) override;
    void setErrorMask(std::uint32_t mask) override;
    TransportStats stats() const override { return stats_; }
    std::string name() const override { return interface_; }
    int pollFd() const override { return fd_; }

    /// The error mask the kernel holds for this socket (getsockopt CAN_RAW_ERR_FILTER), or -1.
    long long kernelErrorMask() const;
    /// The last error of setFilters / setErrorMask (not the real-time path), empty when none.
    const std::string& lastError() const { return lastError_; }
    /// errno of the last failed send (0 when none); send itself only counts and returns a status.
    int lastSendErrno() const { return lastSendErrno_; }

private:
    /// The interface's index, after checking it is an up CAN interface (FD capable if asked).
    static Result<int> checkInterface(int s, const std::string& interface, const SocketCanOptions& options);
    static Status configureSocket(int s, const SocketCanOptions& options);
    static Status bindSocket(int s, int ifindex);

    int fd_ = -1;
    std::string interface_;
    SocketCanOptions options_;
    std::uint32_t userErrorMask_ = 0;
    TransportStats stats_;
    ReceiveStampConverter stamps_;
    std::string lastError_;
    int lastSendErrno_ = 0;
};

/// "EAFNOSUPPORT", "ENODEV", ... (falls back to the number).
std::string errnoName(int e);

} // namespace ns::can
