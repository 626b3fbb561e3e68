#!/usr/bin/env python3
"""Values of Ken Perlin's 2002 "improved noise" (the published Java reference, ImprovedNoise),
computed here independently in double precision, for tessera's test of its own implementation
(crates/tessera/src/texture/noise.rs). Run: python3 scripts/improved_noise_reference.py"""
import math

PERMUTATION = [151,160,137,91,90,15,131,13,201,95,96,53,194,233,7,225,140,36,103,30,69,142,8,99,37,
240,21,10,23,190,6,148,247,120,234,75,0,26,197,62,94,252,219,203,117,35,11,32,57,177,33,88,237,149,
56,87,174,20,125,136,171,168,68,175,74,165,71,134,139,48,27,166,77,146,158,231,83,111,229,122,60,211,
133,230,220,105,92,41,55,46,245,40,244,102,143,54,65,25,63,161,1,216,80,73,209,76,132,187,208,89,18,
169,200,196,135,130,116,188,159,86,164,100,109,198,173,186,3,64,52,217,226,250,124,123,5,202,38,147,
118,126,255,82,85,212,207,206,59,227,47,16,58,17,182,189,28,42,223,183,170,213,119,248,152,2,44,154,
163,70,221,153,101,155,167,43,172,9,129,22,39,253,19,98,108,110,79,113,224,232,178,185,112,104,218,
246,97,228,251,34,242,193,238,210,144,12,191,179,162,241,81,51,145,235,249,14,239,107,49,192,214,31,
181,199,106,157,184,84,204,176,115,121,50,45,127,4,150,254,138,236,205,93,222,114,67,29,24,72,243,
141,128,195,78,66,215,61,156,180]
P = PERMUTATION + PERMUTATION

def fade(t): return t * t * t * (t * (t * 6 - 15) + 10)
def lerp(t, a, b): return a + t * (b - a)
def grad(h, x, y, z):
    h &= 15
    u = x if h < 8 else y
    v = y if h < 4 else (x if h in (12, 14) else z)
    return (u if h & 1 == 0 else -u) + (v if h & 2 == 0 else -v)

def noise(x, y, z):
    X, Y, Z = int(math.floor(x)) & 255, int(math.floor(y)) & 255, int(math.floor(z)) & 255
    x -= math.floor(x); y -= math.floor(y); z -= math.floor(z)
    u, v, w = fade(x), fade(y), fade(z)
    A = P[X] + Y; AA = P[A] + Z; AB = P[A + 1] + Z
    B = P[X + 1] + Y; BA = P[B] + Z; BB = P[B + 1] + Z
    return lerp(w, lerp(v, lerp(u, grad(P[AA], x, y, z), grad(P[BA], x - 1, y, z)),
                           lerp(u, grad(P[AB], x, y - 1, z), grad(P[BB], x - 1, y - 1, z))),
                   lerp(v, lerp(u, grad(P[AA + 1], x, y, z - 1), grad(P[BA + 1], x - 1, y, z - 1)),
                           lerp(u, grad(P[AB + 1], x, y - 1, z - 1), grad(P[BB + 1], x - 1, y - 1, z - 1))))

if __name__ == "__main__":
    assert sorted(PERMUTATION) == list(range(256))
    for p in [(3.14, 42.0, 7.0), (0.5, 0.5, 0.5), (1.25, -2.75, 3.5), (-7.3, 0.1, 12.9), (100.7, 200.3, -300.9), (0.1, 0.2, 0.3)]:
        print(f"({p[0]}, {p[1]}, {p[2]}) -> {noise(*p)!r}")
