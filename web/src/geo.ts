// Local ENU metres <-> WGS84 latitude/longitude, through ECEF (the same exact transform
// skyroute.geo does with pymap3d), so the map puts a path where the exports put it.

const A = 6378137.0; // WGS84 semi-major axis
const F = 1 / 298.257223563;
const E2 = F * (2 - F);

const rad = Math.PI / 180;

function toEcef(lat: number, lon: number, h: number): [number, number, number] {
  const sl = Math.sin(lat * rad), cl = Math.cos(lat * rad);
  const n = A / Math.sqrt(1 - E2 * sl * sl);
  return [(n + h) * cl * Math.cos(lon * rad), (n + h) * cl * Math.sin(lon * rad), (n * (1 - E2) + h) * sl];
}

function fromEcef(x: number, y: number, z: number): [number, number, number] {
  const lon = Math.atan2(y, x);
  const p = Math.hypot(x, y);
  let lat = Math.atan2(z, p * (1 - E2));
  let h = 0;
  for (let i = 0; i < 8; i++) {
    const sl = Math.sin(lat);
    const n = A / Math.sqrt(1 - E2 * sl * sl);
    h = p / Math.cos(lat) - n;
    lat = Math.atan2(z, p * (1 - (E2 * n) / (n + h)));
  }
  return [lat / rad, lon / rad, h];
}

export class Enu {
  private readonly o: [number, number, number];
  private readonly lat0: number;
  private readonly lon0: number;
  private readonly h0: number;

  constructor(origin: number[]) {
    this.lat0 = origin[0];
    this.lon0 = origin[1];
    this.h0 = origin[2] ?? 0;
    this.o = toEcef(this.lat0, this.lon0, this.h0);
  }

  /** [x, y, z] east/north/up metres -> [lat, lon, alt]. */
  toGeodetic(x: number, y: number, z = 0): [number, number, number] {
    const sl = Math.sin(this.lat0 * rad), cl = Math.cos(this.lat0 * rad);
    const so = Math.sin(this.lon0 * rad), co = Math.cos(this.lon0 * rad);
    const dx = -so * x - sl * co * y + cl * co * z;
    const dy = co * x - sl * so * y + cl * so * z;
    const dz = cl * y + sl * z;
    return fromEcef(this.o[0] + dx, this.o[1] + dy, this.o[2] + dz);
  }

  /** [lat, lon, alt] -> [x, y, z] metres (alt defaults to the origin's). */
  toLocal(lat: number, lon: number, alt = this.h0): [number, number, number] {
    const [x, y, z] = toEcef(lat, lon, alt);
    const dx = x - this.o[0], dy = y - this.o[1], dz = z - this.o[2];
    const sl = Math.sin(this.lat0 * rad), cl = Math.cos(this.lat0 * rad);
    const so = Math.sin(this.lon0 * rad), co = Math.cos(this.lon0 * rad);
    return [-so * dx + co * dy, -sl * co * dx - sl * so * dy + cl * dz, cl * co * dx + cl * so * dy + sl * dz];
  }
}
