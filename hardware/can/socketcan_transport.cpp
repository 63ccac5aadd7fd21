#include "hardware/can/socketcan_transport.hpp"

#include "hardware/can/can_clock.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/socket_receive.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>
#include <vector>

namespace ns::can {

std::string errnoName(int e)
{
    if (const char* n = strerrorname_np(e)) return n;
    return "errno " + std::to_string(e);
}

namespace {

std::string errnoText(int e)
{
    return errnoName(e) + " (" + std::strerror(e) + ")";
}

} // namespace

SocketCanTransport::~SocketCanTransport()
{
    close();
}

void SocketCanTransport::close()
{
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

Status SocketCanTransport::open(const std::string& interface, const SocketCanOptions& options)
{
    close();
    stats_ = {};
    stamps_ = {};
    userErrorMask_ = 0;
    lastError_.clear();
    lastSendErrno_ = 0;
    interface_ = interface;
    options_ = options;

    const std::string what = "CAN interface '" + interface + "'";
    if (interface.empty() || interface.size() >= IFNAMSIZ || interface.find('/') != std::string::npos) {
        return Error{what, "invalid name (1 to " + std::to_string(IFNAMSIZ - 1) + " characters, no '/')"};
    }
    const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s < 0) {
        const int e = errno;
        if (e == EAFNOSUPPORT)
            return Error{what, "this kernel has no SocketCAN support (socket(PF_CAN) failed: EAFNOSUPPORT)"};
        return Error{what, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errnoText(e)};
    }
    const Result<int> ifindex = checkInterface(s, interface, options);
    Status st = ifindex.ok() ? configureSocket(s, options) : Status(ifindex.error());
    if (st.ok()) st = bindSocket(s, *ifindex);
    if (!st.ok()) {
        ::close(s);
        return Error{what, st.error().why};
    }
    fd_ = s;
    return {};
}

Result<int> SocketCanTransport::checkInterface(int s, const std::string& interface, const SocketCanOptions& options)
{
    ifreq ifr{};
    std::memcpy(ifr.ifr_name, interface.c_str(), interface.size());
    if (::ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
        const int e = errno;
        if (e == ENODEV) return Error{{}, "not found"};
        return Error{{}, "SIOCGIFINDEX failed: " + errnoText(e)};
    }
    const int ifindex = ifr.ifr_ifindex;
    if (::ioctl(s, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
        return Error{{}, "not a CAN interface"};
    }
    if (::ioctl(s, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
        return Error{{}, "down (bring it up: ip link set " + interface + " up)"};
    }
    if (options.fd) {
        if (::ioctl(s, SIOCGIFMTU, &ifr) < 0) return Error{{}, "SIOCGIFMTU failed: " + errnoText(errno)};
        if (ifr.ifr_mtu < static_cast<int>(CANFD_MTU)) {
            return Error{{},
                         "not CAN FD capable (MTU " + std::to_string(ifr.ifr_mtu) +
                             "); open it without fd or set the interface to CAN FD (MTU 72)"};
        }
    }
    return ifindex;
}

Status SocketCanTransport::configureSocket(int s, const SocketCanOptions& options)
{
    const auto setOpt = [s](int level, int name, int value, const char* option) -> Status {
        if (::setsockopt(s, level, name, &value, sizeof value) < 0) {
            return Error{{}, std::string("setsockopt(") + option + ") failed: " + errnoText(errno)};
        }
        return {};
    };
    Status st;
    if (options.fd) st = setOpt(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1, "CAN_RAW_FD_FRAMES");
    if (st.ok() && options.receiveOwn) st = setOpt(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 1, "CAN_RAW_RECV_OWN_MSGS");
    // SO_TIMESTAMP only: with it set, SIOCGSTAMP would answer ENOENT, so never mix the two.
    if (st.ok()) st = setOpt(SOL_SOCKET, SO_TIMESTAMP, 1, "SO_TIMESTAMP");
    if (st.ok()) st = setOpt(SOL_SOCKET, SO_RXQ_OVFL, 1, "SO_RXQ_OVFL");
    if (st.ok() && options.receiveBufferBytes > 0)
        st = setOpt(SOL_SOCKET, SO_RCVBUF, options.receiveBufferBytes, "SO_RCVBUF");
    if (!st.ok()) return st;
    const can_err_mask_t errMask = err::kStateClasses;
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errMask, sizeof errMask) < 0) {
        return Error{{}, std::string("setsockopt(CAN_RAW_ERR_FILTER) failed: ") + errnoText(errno)};
    }
    return {};
}

Status SocketCanTransport::bindSocket(int s, int ifindex)
{
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
        return Error{{}, "cannot bind: " + errnoText(errno)};
    }
    return {};
}

SendResult SocketCanTransport::send(const CanFrame& frame)
{
    if (fd_ < 0) return SendResult::Error;
    canfd_frame cf{};
    if (frame.error) {
        cf.can_id = (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
    } else {
        const std::uint32_t mask = frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
        if (frame.id & ~mask) return SendResult::Invalid;
        cf.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0U) | (frame.rtr ? CAN_RTR_FLAG : 0U);
    }
    std::size_t size = CAN_MTU;
    if (frame.fd) {
        if (!options_.fd || frame.rtr || frame.error || !isValidFdLength(frame.len)) return SendResult::Invalid;
        cf.flags = frame.brs ? CANFD_BRS : 0;
        size = CANFD_MTU;
    } else if (frame.len > CAN_MAX_DLEN) {
        return SendResult::Invalid;
    }
    cf.len = frame.len;
    std::memcpy(cf.data, frame.data.data(), frame.len);
    const ssize_t n = ::send(fd_, &cf, size, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(size)) {
        ++stats_.txFrames;
        return SendResult::Ok;
    }
    const int e = n < 0 ? errno : EIO;
    lastSendErrno_ = e;
    ++stats_.txDropped;
    if (stats_.state == BusState::BusOff) return SendResult::BusOff;
    switch (e) {
    case EAGAIN:
    case ENOBUFS: return SendResult::WouldBlock;
    case EINVAL: return SendResult::Invalid;
    default: return SendResult::Error;
    }
}

bool SocketCanTransport::receive(CanFrame& frame)
{
    if (fd_ < 0) return false;
    canfd_frame cf;
    // Bounded: error frames consumed only for the bus state are skipped, up to this many per call.
    for (int attempt = 0; attempt < 64; ++attempt) {
        const ReceivedDatagram got = receiveDatagram(fd_, &cf, sizeof cf);
        const ssize_t n = got.size;
        if (n < 0) return false;
        if (got.dropsKnown) stats_.rxDropped = got.drops;
        if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) continue;
        frame.timestampNs = stamps_.toMonotonic(got.wallStampNs);

        const bool isFd = n == static_cast<ssize_t>(CANFD_MTU);
        frame.fd = isFd;
        frame.brs = isFd && (cf.flags & CANFD_BRS);
        frame.len = std::min<std::uint8_t>(cf.len, isFd ? CANFD_MAX_DLEN : CAN_MAX_DLEN);
        std::memcpy(frame.data.data(), cf.data, frame.len);
        if (cf.can_id & CAN_ERR_FLAG) {
            frame.error = true;
            frame.extended = false;
            frame.rtr = false;
            frame.id = cf.can_id & CAN_ERR_MASK;
            applyErrorFrame(stats_, decodeErrorFrame(frame));
            if ((frame.id & userErrorMask_) == 0) continue;
            return true;
        }
        frame.error = false;
        frame.extended = cf.can_id & CAN_EFF_FLAG;
        frame.rtr = cf.can_id & CAN_RTR_FLAG;
        frame.id = cf.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
        ++stats_.rxFrames;
        return true;
    }
    return false;
}

void SocketCanTransport::setFilters(std::span<const CanFilter> filters)
{
    if (fd_ < 0) return;
    if (filters.size() > CAN_RAW_FILTER_MAX) {
        lastError_ = "too many CAN filters (" + std::to_string(filters.size()) + ", at most " +
                     std::to_string(CAN_RAW_FILTER_MAX) + "); filters unchanged";
        return;
    }
    std::vector<can_filter> k;
    k.reserve(filters.size() + 1);
    for (const auto& f : filters)
        k.push_back({f.id | (f.invert ? CAN_INV_FILTER : 0U), f.mask});
    // An empty kernel list would receive nothing; ours means "everything".
    if (k.empty()) k.push_back({0, 0});
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(),
                     static_cast<socklen_t>(k.size() * sizeof(can_filter))) < 0) {
        lastError_ = "setsockopt(CAN_RAW_FILTER) failed: " + errnoText(errno);
        return;
    }
    lastError_.clear();
}

void SocketCanTransport::setErrorMask(std::uint32_t mask)
{
    userErrorMask_ = mask & CAN_ERR_MASK;
    if (fd_ < 0) return;
    const can_err_mask_t kernelMask = userErrorMask_ | err::kStateClasses;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &kernelMask, sizeof kernelMask) < 0) {
        lastError_ = "setsockopt(CAN_RAW_ERR_FILTER) failed: " + errnoText(errno);
        return;
    }
    lastError_.clear();
}

long long SocketCanTransport::kernelErrorMask() const
{
    if (fd_ < 0) return -1;
    can_err_mask_t mask = 0;
    socklen_t len = sizeof mask;
    if (::getsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, &len) < 0) return -1;
    return mask;
}

} // namespace ns::can
