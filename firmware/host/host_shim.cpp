#include "Dynamixel2Arduino.h"

uint32_t host_micros = 0;
int host_led = 0;
HardwareSerial Serial, Serial1, Serial2;
HostServo host_servos[9];

void host_servos_reset() {
  for (int id = 1; id <= 8; ++id) {
    HostServo& s = host_servos[id];
    memset(s.table, 0, sizeof s.table);
    s.table[3] = (uint8_t)id;
    s.table[8] = 0xFF; s.table[9] = 0x03;    // CCW angle limit 1023
    s.table[11] = 70;                         // temperature limit
    s.table[30] = 0; s.table[31] = 2;         // goal 512
    s.table[36] = 0; s.table[37] = 2;         // present position 512
    s.table[42] = 120; s.table[43] = 30;      // 12.0 V, 30 C
    s.answering = true;
  }
}

// The servo whose ID register is `id` (slot k holds the servo that had ID k at reset).
static HostServo* find(uint8_t id) {
  for (int k = 1; k <= 8; ++k)
    if (host_servos[k].table[3] == id && host_servos[k].answering) return &host_servos[k];
  return nullptr;
}

int32_t Dynamixel2Arduino::read(uint8_t id, uint16_t addr, uint16_t n, uint8_t* buf, uint16_t cap, uint32_t) {
  HostServo* s = find(id);
  if (!s || addr + n > 50 || n > cap) return 0;
  memcpy(buf, s->table + addr, n);
  last_error_ = s->table[43] > s->table[11] ? 0x04 : 0;
  return n;
}

bool Dynamixel2Arduino::write(uint8_t id, uint16_t addr, const uint8_t* data, uint16_t n, uint32_t) {
  HostServo* s = find(id);
  if (!s || addr + n > 50) return false;
  memcpy(s->table + addr, data, n);
  return true;
}

bool Dynamixel2Arduino::txInstPacket(uint8_t id, uint8_t inst, uint8_t* p, uint16_t len) {
  if (id != 0xFE || inst != 0x83 || len < 2) return false;
  uint8_t addr = p[0], size = p[1];
  for (uint16_t k = 2; k + size < len + 1; k += size + 1) {
    HostServo* s = find(p[k]);
    if (s) memcpy(s->table + addr, p + k + 1, size);
  }
  sync_writes++;
  return true;
}
