"""The navigation software's side of OpenIGTLink, for the navigation case: raw bytes crafted here
(not the project's code): header version 1 (58 bytes, big-endian: version, type[12],
device name[20], time stamp, body size, CRC-64 ECMA-182 of the body), TRANSFORM bodies (12 float32:
the rotation column by column, then the translation in mm) and the STATUS replies read back."""

import socket
import struct
import threading
import time

HEADER = struct.Struct(">H12s20sQQQ")  # 58 bytes
POLY = 0x42F0E1EBA9EA3693  # CRC-64 ECMA-182, MSB first, initial value 0, no final xor (igtl_util.c)
MASK = (1 << 64) - 1


def _table():
    table = []
    for i in range(256):
        crc = i << 56
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & MASK if crc & (1 << 63) else (crc << 1) & MASK
        table.append(crc)
    return table


TABLE = _table()


def crc64(data):
    crc = 0
    for b in data:
        crc = TABLE[((crc >> 56) ^ b) & 0xFF] ^ ((crc << 8) & MASK)
    return crc


assert crc64(b"123456789") == 0x6C40DF5F0B497347  # the CRC-64/ECMA-182 check value


def message(kind, device, body, stamp=0.0):
    stamp_fixed = (int(stamp) << 32) | int((stamp - int(stamp)) * 2**32)
    header = HEADER.pack(1, kind.encode("ascii"), device.encode("ascii"), stamp_fixed, len(body), crc64(body))
    return header + body


def transform(device, position_mm):
    """TRANSFORM `device`: identity rotation at `position_mm` (x, y, z)."""
    rotation = (1, 0, 0, 0, 1, 0, 0, 0, 1)  # column by column
    return message("TRANSFORM", device, struct.pack(">12f", *rotation, *position_mm))


def parse_status(body):
    """(code, subcode, error name, message) of a STATUS body (code u16, subcode i64, name[20], text)."""
    code, subcode, name = struct.unpack(">Hq20s", body[:30])
    return code, subcode, name.rstrip(b"\0").decode("ascii", "replace"), \
        body[30:].split(b"\0")[0].decode("utf-8", "replace")


class NavigationPeer:
    """A connection to the console's OpenIGTLink server: sends plans, keeps the STATUS replies
    (every other message the console streams is read and dropped, so its queue never fills)."""

    def __init__(self, port, log, timeout=60):
        self.log = log
        deadline = time.monotonic() + timeout
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        self.sock.settimeout(1.0)
        self.replies = []  # (device, code, subcode, error name, message)
        self.counts = {}   # (type, device) -> messages received
        self.lock = threading.Lock()
        self.stop = False
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        buf = b""
        while not self.stop:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            if not data:
                return
            buf += data
            while len(buf) >= HEADER.size:
                _, kind, device, _, size, crc = HEADER.unpack(buf[:HEADER.size])
                if len(buf) < HEADER.size + size:
                    break
                body, buf = buf[HEADER.size:HEADER.size + size], buf[HEADER.size + size:]
                kind = kind.rstrip(b"\0").decode("ascii", "replace")
                device = device.rstrip(b"\0").decode("ascii", "replace")
                with self.lock:
                    self.counts[(kind, device)] = self.counts.get((kind, device), 0) + 1
                    if kind == "STATUS" and crc == crc64(body):
                        self.replies.append((device, *parse_status(body)))

    def send(self, data):
        self.sock.sendall(data)

    def reply(self, device, name):
        """The first STATUS reply to `device` with error name `name`, or None."""
        with self.lock:
            return next((r for r in self.replies if r[0] == device and r[3] == name), None)

    def close(self):
        self.stop = True
        try:
            self.sock.close()
        except OSError:
            pass
        self.reader.join(timeout=3)
