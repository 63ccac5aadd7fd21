#pragma once
// One non-blocking read of a datagram with the kernel's receive stamp (SO_TIMESTAMP) and the
// socket's drop count (SO_RXQ_OVFL): the read of the SocketCAN and the loopback transports. No
// allocation, one syscall.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/types.h>

namespace ns::can {

struct ReceivedDatagram {
    ssize_t size = -1;            ///< bytes read; < 0: nothing there (errno says why)
    std::int64_t wallStampNs = 0; ///< the kernel's receive time (CLOCK_REALTIME); 0: none came
    bool dropsKnown = false;      ///< an SO_RXQ_OVFL count came with the datagram
    std::uint32_t drops = 0;      ///< the socket's receive-queue drops so far
};

/// recvmsg(MSG_DONTWAIT) of one datagram into `data` (`size` bytes of room); `from`, when given,
/// gets the sender's address.
inline ReceivedDatagram receiveDatagram(int fd, void* data, std::size_t size, sockaddr_in* from = nullptr)
{
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    iovec iov{data, size};
    msghdr msg{};
    msg.msg_name = from;
    msg.msg_namelen = from ? sizeof *from : 0;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    ReceivedDatagram r;
    r.size = ::recvmsg(fd, &msg, MSG_DONTWAIT);
    if (r.size < 0) return r;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SCM_TIMESTAMP) {
            timeval tv;
            std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
            r.wallStampNs = static_cast<std::int64_t>(tv.tv_sec) * 1000000000LL + tv.tv_usec * 1000LL;
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
            std::memcpy(&r.drops, CMSG_DATA(c), sizeof r.drops);
            r.dropsKnown = true;
        }
    }
    return r;
}

} // namespace ns::can
