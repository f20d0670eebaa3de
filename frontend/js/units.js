// Units from field-name suffixes (inner_clearance_um -> "µm"), and readable labels.

// Longest suffixes first so "_kg_m3" wins over "_m3" and "_mm_s" over "_s".
const SUFFIXES = [
  ["_kg_m3", "kg/m³"], ["_m_s2", "m/s²"], ["_mm_s", "mm/s"], ["_Ns_m", "N·s/m"],
  ["_kgm2", "kg·m²"], ["_mPas", "mPa·s"], ["_N_m", "N/m"], ["_gmm", "g·mm"],
  ["_GPa", "GPa"], ["_MPa", "MPa"], ["_rpm", "rpm"], ["_deg", "°"], ["_bar", "bar"],
  ["_um", "µm"], ["_mm", "mm"], ["_Hz", "Hz"], ["_kg", "kg"], ["_C", "°C"], ["_W", "W"],
  ["_g", "g"], ["_s", "s"], ["_m", "m"], ["_K", "K"], ["_Pa", "Pa"], ["_N", "N"],
];

const UNIT_WORDS = { um: "µm", degC: "°C", C: "°C", kgm2: "kg·m²", kg_m3: "kg/m³", m_s2: "m/s²",
  mPas: "mPa·s", gmm: "g·mm", deg: "°", mm_s: "mm/s", Ns_m: "N·s/m", N_m: "N/m" };

/** Split "inner_clearance_um" into {base: "inner_clearance", unit: "µm"}. */
export function splitUnit(key) {
  const k = String(key);
  for (const [suf, unit] of SUFFIXES) {
    if (k.length > suf.length && k.endsWith(suf)) return { base: k.slice(0, -suf.length), unit };
  }
  return { base: k, unit: "" };
}

export function unitOf(key) {
  return splitUnit(key).unit;
}

/** Pretty unit for a unit string given by the API ("um" -> "µm"). */
export function prettyUnit(u) {
  if (!u) return "";
  return UNIT_WORDS[u] || u;
}

const SPECIAL = { Ip: "Ip (polar)", Id: "Id (diam.)", E: "E (Young's modulus)",
  G: "G (shear modulus)", n_theta: "grid n θ", n_z: "grid n z", unbalance_phase: "unb. phase" };

export function labelOf(key) {
  const { base } = splitUnit(key);
  if (SPECIAL[base]) return SPECIAL[base];
  return base.replace(/_/g, " ");
}

/** Last segment of a dotted path, skipping list indices. */
export function leafKey(path) {
  const parts = String(path).split(".");
  for (let i = parts.length - 1; i >= 0; i--) if (!/^\d+$/.test(parts[i])) return parts[i];
  return parts[parts.length - 1];
}
