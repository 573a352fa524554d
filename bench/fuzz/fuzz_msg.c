/* fuzz_msg.c - libFuzzer target: every lcm-gen message decoder as the bus
 * runs it. Input: byte 0 picks the message type (and its channel), the rest
 * is the datagram. The bus decodes it, drops other runs' traffic, serves
 * resend requests from its history, and the consumer side applies
 * bct_grid_msg_check / bct_cavity_msg_check against a 12^3 lattice. */
#include "bus.c"
#include "fuzz_bus.h"

static const char *const fuzz_channels[] = {
    BCT_CH_HELLO, BCT_CH_HEARTBEAT, BCT_CH_STEP, BCT_CH_DONE,
    BCT_CH_STRAIN, BCT_CH_CAVITY, BCT_CH_RESEND, BCT_CH_STRAIN ".CHUNK",
};

/* A grid in the history, so resend requests find something to serve. */
static void fuzz_keep_history(bct_bus *bus)
{
    static float v[8 * 8 * 8];
    bct_grid3d_t g = {.step = 3, .quantity = "q", .unit = "1", .unit_raw = "1",
                      .layout = BCT_GRID3D_T_LATTICE, .nx = 8, .ny = 8, .nz = 8, .n = 512, .values = v};
    bct_bus_publish_grid(bus, BCT_CH_TGF, &g);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    bct_bus *bus = fuzz_bus_get();
    if (!ready) {
        fuzz_keep_history(bus);
        ready = 1;
    }
    if (size < 1)
        return 0;
    fuzz_bus_receive(bus, fuzz_channels[data[0] % 8], data + 1, size - 1);
    fuzz_bus_drain(bus);
    fuzz_bus_reset(bus);
    return 0;
}
