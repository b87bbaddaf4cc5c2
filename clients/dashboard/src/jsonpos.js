// Where a JSON pointer (RFC 6901) points in a JSON text: a small parser that records, for every
// value, the offsets of its key (or array element) and of the value itself. Used to highlight the
// line of each problem the server reports.

export function escapePointerToken(t) {
  return String(t).replace(/~/g, '~0').replace(/\//g, '~1');
}

// Parses `text`; answers {spans: Map(pointer -> {start, end, keyStart}), error: {offset, message}|null}.
// Parsing stops at the first syntax error, keeping the spans found so far.
export function locateAll(text) {
  const spans = new Map();
  let i = 0;
  const fail = (message) => {
    const e = new Error(message);
    e.offset = i;
    throw e;
  };
  const ws = () => {
    while (i < text.length && /\s/.test(text[i])) i++;
  };
  const str = () => {
    if (text[i] !== '"') fail('expected a string');
    i++;
    let out = '';
    while (i < text.length && text[i] !== '"') {
      if (text[i] === '\\') {
        const c = text[i + 1];
        if (c === 'u') {
          out += String.fromCharCode(parseInt(text.slice(i + 2, i + 6), 16));
          i += 6;
          continue;
        }
        out += { n: '\n', t: '\t', r: '\r', b: '\b', f: '\f' }[c] ?? c;
        i += 2;
        continue;
      }
      out += text[i++];
    }
    if (text[i] !== '"') fail('unterminated string');
    i++;
    return out;
  };
  const value = (pointer, keyStart) => {
    ws();
    const start = i;
    const c = text[i];
    if (c === '{') {
      i++;
      ws();
      if (text[i] === '}') i++;
      else {
        for (;;) {
          ws();
          const ks = i;
          const k = str();
          ws();
          if (text[i] !== ':') fail('expected ":"');
          i++;
          value(`${pointer}/${escapePointerToken(k)}`, ks);
          ws();
          if (text[i] === ',') {
            i++;
            continue;
          }
          if (text[i] === '}') {
            i++;
            break;
          }
          fail('expected "," or "}"');
        }
      }
    } else if (c === '[') {
      i++;
      ws();
      if (text[i] === ']') i++;
      else {
        for (let n = 0; ; n++) {
          ws();
          value(`${pointer}/${n}`, i);
          ws();
          if (text[i] === ',') {
            i++;
            continue;
          }
          if (text[i] === ']') {
            i++;
            break;
          }
          fail('expected "," or "]"');
        }
      }
    } else if (c === '"') str();
    else {
      const m = /^(-?\d+(\.\d+)?([eE][+-]?\d+)?|true|false|null)/.exec(text.slice(i, i + 64));
      if (!m) fail('unexpected character');
      i += m[0].length;
    }
    spans.set(pointer, { start, end: i, keyStart: keyStart ?? start });
  };
  try {
    value('', 0);
    ws();
    if (i < text.length) fail('text after the document');
    return { spans, error: null };
  } catch (e) {
    return { spans, error: { offset: e.offset ?? i, message: e.message } };
  }
}

export function lineOf(text, offset) {
  let n = 1;
  for (let k = 0; k < offset && k < text.length; k++) if (text[k] === '\n') n++;
  return n;
}

// The line a problem at `pointer` belongs on: its key's line, else (a missing key) the line of the
// nearest existing parent. `message` may carry "line N, column M" (a parse error).
export function problemLine(text, pointer, located, message = '') {
  const m = /line (\d+), column (\d+)/.exec(message);
  if (m && (pointer === '' || pointer == null)) return { line: Number(m[1]), exact: true };
  const { spans, error } = located || locateAll(text);
  if ((pointer === '' || pointer == null) && error) return { line: lineOf(text, error.offset), exact: true };
  let p = pointer || '';
  for (;;) {
    const s = spans.get(p);
    if (s) return { line: lineOf(text, s.keyStart), exact: p === pointer, offset: s.keyStart, end: s.end };
    if (p === '') return { line: 1, exact: false };
    p = p.slice(0, p.lastIndexOf('/'));
  }
}
