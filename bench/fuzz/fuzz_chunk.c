/* fuzz_chunk.c - libFuzzer target: reassembly of chunked messages. Input: a
 * sequence of datagrams, each a 2-byte little-endian length and that many
 * bytes of an encoded chunk_t, all received on BCT_STRAIN.CHUNK (first byte
 * of the input even) or BCT_CAVITY.CHUNK (odd). Chunks may arrive in any
 * order, twice, with fields that disagree with each other or with the
 * message they claim to belong to; after every datagram the receiver asks
 * for what it misses (bct_bus_request), as a waiting component does. */
#include "bus.c"
#include "fuzz_bus.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bct_bus *bus = fuzz_bus_get();
    if (size < 1)
        return 0;
    const char *channel = data[0] % 2 ? BCT_CH_CAVITY ".CHUNK" : BCT_CH_STRAIN ".CHUNK";
    size_t pos = 1;
    while (pos + 2 <= size) {
        size_t len = (size_t)data[pos] | (size_t)data[pos + 1] << 8;
        pos += 2;
        if (len > size - pos)
            len = size - pos;
        fuzz_bus_receive(bus, channel, data + pos, len);
        pos += len;
        fuzz_bus_drain(bus);
    }
    bct_bus_request(bus, data[0] % 2 ? BCT_CH_CAVITY : BCT_CH_STRAIN, 1);
    fuzz_bus_drain(bus);
    fuzz_bus_reset(bus);
    return 0;
}
