// The other side of homeward's flight-log tests: a ULog file read with @foxglove/ulog, an
// independent reader (the one Foxglove Studio opens PX4 logs with).
//
//   node ulog_reader.js FILE.ulg
//   stdout, one fact per line (64-bit integers in decimal, arrays comma-separated):
//     version N
//     info KEY VALUE
//     topic NAME COUNT
//     first NAME FIELD VALUE      (the topic's first record)
//     last NAME FIELD VALUE       (its last)
//     log LEVEL TIMESTAMP MESSAGE
//     dropouts N
//   node ulog_reader.js FILE.ulg --rows TOPIC[,TOPIC...]
//     row NAME FIELD=VALUE FIELD=VALUE ...   (every record of those topics, in file order)
'use strict';
const { MessageType, ULog } = require('@foxglove/ulog');
const { FileReader } = require('@foxglove/ulog/node');

function plain(value) {
  if (typeof value === 'bigint') return value.toString();
  if (Array.isArray(value) || ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (value && typeof value === 'object') {
    const out = {};
    for (const [k, v] of Object.entries(value)) out[k] = plain(v);
    return out;
  }
  return value;
}

async function main() {
  const ulog = new ULog(new FileReader(process.argv[2]));
  await ulog.open();
  const header = ulog.header;
  const out = { version: header.version, info: {}, topics: {}, logs: [], dropouts: 0 };
  for (const [key, value] of header.information) out.info[key] = plain(value);
  for (const sub of ulog.subscriptions.values()) {
    out.topics[sub.name] = { count: 0, fields: sub.fields.map((f) => f.name) };
  }
  const rowTopics = process.argv[3] === '--rows' ? new Set(process.argv[4].split(',')) : null;
  const rows = [];
  for await (const msg of ulog.readMessages()) {
    if (msg.type === MessageType.Data) {
      const name = ulog.subscriptions.get(msg.msgId).name;
      const topic = out.topics[name];
      const value = plain(msg.value);
      if (rowTopics && rowTopics.has(name)) {
        rows.push(`row ${name} ` + topic.fields.map((f) => `${f}=${[].concat(value[f]).join(',')}`).join(' '));
      }
      if (topic.count === 0) topic.first = value;
      topic.last = value;
      topic.count += 1;
    } else if (msg.type === MessageType.Log) {
      out.logs.push({ level: msg.logLevel, timestamp: msg.timestamp.toString(),
                      message: msg.message });
    } else if (msg.type === MessageType.Dropout) {
      out.dropouts += 1;
    }
  }
  if (rowTopics) {
    process.stdout.write(rows.join('\n') + '\n');
    return;
  }
  const lines = [`version ${out.version}`];
  for (const [k, v] of Object.entries(out.info)) lines.push(`info ${k} ${v}`);
  for (const [name, t] of Object.entries(out.topics)) {
    lines.push(`topic ${name} ${t.count}`);
    for (const which of ['first', 'last']) {
      if (!t[which]) continue;
      for (const f of t.fields) lines.push(`${which} ${name} ${f} ${[].concat(t[which][f]).join(',')}`);
    }
  }
  for (const l of out.logs) lines.push(`log ${l.level} ${l.timestamp} ${l.message}`);
  lines.push(`dropouts ${out.dropouts}`);
  process.stdout.write(lines.join('\n') + '\n');
}

main().catch((e) => {
  process.stderr.write(`ulog_reader: ${e.stack || e}\n`);
  process.exit(1);
});
