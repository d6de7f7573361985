// The other side of homeward's MAVLink interoperability test, built on node-mavlink, an
// independent implementation generated from the same XML definitions.
//
//   node mavlink_peer.js decode KEYHEX   stdin: one frame per line in hex
//                                        stdout: "NAME sysid=.. compid=.. seq=.. signed=0|1
//                                        sig_ok=0|1 field=value ..." per frame
//   node mavlink_peer.js encode KEYHEX   stdin: "NAME sysid compid seq sign ts_ms field=value .."
//                                        stdout: the frame in hex
// Values: numbers; arrays as comma-separated numbers; char arrays as hex of their bytes.
'use strict';
const readline = require('readline');
const { MavLinkProtocolV2, MavLinkPacketSplitter, MavLinkPacketParser, minimal, common } =
  require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const BY_NAME = {};
for (const clazz of Object.values(REGISTRY)) BY_NAME[clazz.MSG_NAME] = clazz;

const [mode, keyHex] = process.argv.slice(2);
const key = Buffer.from(keyHex || '', 'hex');

function format(field, value) {
  if (field.type.startsWith('char')) return Buffer.from(String(value), 'latin1').toString('hex');
  if (Array.isArray(value)) return value.map((v) => String(v)).join(',');
  return String(value);
}

function parseValue(field, text) {
  if (field.type.startsWith('char')) return Buffer.from(text, 'hex').toString('latin1');
  const isInt64 = field.type.includes('int64');
  const one = (t) => (isInt64 ? BigInt(t) : Number(t));
  if (field.length > 0 && !field.type.startsWith('char')) return text.split(',').map(one);
  return one(text);
}

async function decode() {
  const lines = readline.createInterface({ input: process.stdin });
  const bytes = [];
  for await (const line of lines) if (line.trim()) bytes.push(Buffer.from(line.trim(), 'hex'));
  const splitter = new MavLinkPacketSplitter();
  const parser = splitter.pipe(new MavLinkPacketParser());
  const done = new Promise((resolve) => parser.on('end', resolve));
  parser.on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    const signed = packet.signature !== null;
    const sigOk = signed && key.length === 32 && packet.signature.matches(key);
    const fields = clazz.FIELDS.map((f) => `${f.source}=${format(f, data[f.name])}`);
    const h = packet.header;
    process.stdout.write(`${clazz.MSG_NAME} sysid=${h.sysid} compid=${h.compid} seq=${h.seq} ` +
      `signed=${signed ? 1 : 0} sig_ok=${sigOk ? 1 : 0} ${fields.join(' ')}\n`);
  });
  for (const b of bytes) splitter.write(b);
  splitter.end();
  await done;
}

async function encode() {
  const lines = readline.createInterface({ input: process.stdin });
  for await (const line of lines) {
    if (!line.trim()) continue;
    const [name, sysid, compid, seq, sign, tsMs, ...assignments] = line.trim().split(/\s+/);
    const clazz = BY_NAME[name];
    if (!clazz) throw new Error(`unknown message ${name}`);
    const msg = new clazz();
    for (const a of assignments) {
      const [source, text] = a.split('=');
      const field = clazz.FIELDS.find((f) => f.source === source);
      if (!field) throw new Error(`${name} has no field ${source}`);
      msg[field.name] = parseValue(field, text || '');
    }
    // The signed flag is an incompat flag, part of the header the CRC covers: set it first.
    const flags = sign === '1' ? MavLinkProtocolV2.IFLAG_SIGNED : 0;
    const protocol = new MavLinkProtocolV2(Number(sysid), Number(compid), flags);
    let buffer = protocol.serialize(msg, Number(seq));
    if (sign === '1') buffer = protocol.sign(buffer, 0, key, Number(tsMs));
    process.stdout.write(buffer.toString('hex') + '\n');
  }
}

(mode === 'decode' ? decode() : mode === 'encode' ? encode() : Promise.reject(
  new Error('usage: node mavlink_peer.js decode|encode KEYHEX'))).catch((e) => {
  process.stderr.write(`mavlink_peer: ${e.message}\n`);
  process.exit(1);
});
