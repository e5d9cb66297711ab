// RealAnt board firmware for the ROBOTIS OpenCM9.04 (Arduino core "OpenCM904", library Dynamixel2Arduino).
//
// Host link: framed, versioned, CRC-checked frames (realant_edu/hardware/link.py), on the USB serial
// port by default, or on the HC-06 Bluetooth module (define REALANT_HOST_BLUETOOTH: the 4-pin
// serial connector, Serial2, at 115200 baud; set the HC-06 to 115200 with AT+BAUD8 first).
// Servo bus: 8 AX-12A on the TTL bus (Serial1, direction pin 28), Protocol 1.0 at 1 Mbps.
// All the logic (clamping, watchdog, temperature cutoff, telemetry) is in src/realant/board_core.*,
// which the tests compile and run on the PC; this file only connects it to the hardware.

#include <Dynamixel2Arduino.h>

#include "src/realant/board_core.h"

#ifdef REALANT_HOST_BLUETOOTH
#define HOST_SERIAL Serial2
const unsigned long HOST_BAUD = 115200;  // keep telemetry_hz <= 50 at this rate (CONFIG)
#else
#define HOST_SERIAL Serial  // USB CDC: the baud rate is ignored
const unsigned long HOST_BAUD = 1000000;
#endif

#define DXL_SERIAL Serial1
const int DXL_DIR_PIN = 28;  // OpenCM9.04: TTL bus direction
const unsigned long DXL_BAUD = 1000000;
const uint32_t DXL_TIMEOUT_MS = 3;  // a servo answers within about 0.5 ms: 3 ms means it is gone

Dynamixel2Arduino dxl(DXL_SERIAL, DXL_DIR_PIN);

class Dynamixel2ArduinoBus : public realant::ServoBus {
 public:
  bool read(uint8_t id, uint8_t addr, uint8_t n, uint8_t* out, uint8_t* error) {
    int32_t got = dxl.read(id, addr, n, out, n, DXL_TIMEOUT_MS);
    *error = dxl.getLastStatusPacketError();
    return got == n;
  }
  bool write(uint8_t id, uint8_t addr, const uint8_t* data, uint8_t n) {
    return dxl.write(id, addr, data, n, DXL_TIMEOUT_MS);
  }
  void sync_write(uint8_t addr, uint8_t size, const uint8_t* ids, const uint16_t* values, int count) {
    uint8_t p[2 + realant::NUM_SERVOS * 3];
    uint16_t len = 2;
    p[0] = addr;
    p[1] = size;
    for (int k = 0; k < count && k < realant::NUM_SERVOS; ++k) {
      p[len++] = ids[k];
      p[len++] = values[k] & 0xFF;
      if (size == 2) p[len++] = values[k] >> 8;
    }
    dxl.txInstPacket(0xFE, 0x83, p, len);  // broadcast SYNC_WRITE: no status packet comes back
  }
};

class HostSink : public realant::ByteSink {
 public:
  void send(const uint8_t* data, size_t n) { HOST_SERIAL.write(data, n); }
};

Dynamixel2ArduinoBus bus;
HostSink sink;
realant::BoardCore core(bus, sink);

void setup() {
  pinMode(LED_BUILTIN, OUTPUT);
  HOST_SERIAL.begin(HOST_BAUD);
  dxl.begin(DXL_BAUD);
  dxl.setPortProtocolVersion(1.0);
  core.begin(micros());  // torque off, torque limit, safe angle limits on every servo
}

void loop() {
  while (HOST_SERIAL.available() > 0) core.receive((uint8_t)HOST_SERIAL.read(), micros());
  core.tick(micros());
  digitalWrite(LED_BUILTIN, core.torque_on ? HIGH : LOW);
}
