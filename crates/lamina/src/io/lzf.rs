//! LZF (the compression of PCD's `binary_compressed`), written from the format's
//! description: a control byte `c < 32` starts a run of `c + 1` literal bytes; otherwise
//! `c >> 5` is a length code (7 means an extra length byte follows) and the low 5 bits
//! with the next byte give a back-reference offset − 1 (at most 8192 back).

/// Decompresses `src` into exactly `expected` bytes; `Err` with the offset of the
/// first inconsistency.
pub fn lzf_decompress(src: &[u8], expected: usize) -> std::result::Result<Vec<u8>, (usize, String)> {
    // a back-reference of 3 bytes yields at most 264: never reserve more than that ratio allows
    let mut out = Vec::with_capacity(expected.min(src.len().saturating_mul(88) + 32));
    let mut ip = 0;
    while ip < src.len() {
        let ctrl = src[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let n = ctrl + 1;
            if ip + n > src.len() {
                return Err((ip, "literal run goes past the end of the compressed data".into()));
            }
            if out.len() + n > expected {
                return Err((ip, "decompressed data longer than declared".into()));
            }
            out.extend_from_slice(&src[ip..ip + n]);
            ip += n;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                let b = *src.get(ip).ok_or((ip, "truncated back-reference length".to_string()))?;
                len += b as usize;
                ip += 1;
            }
            let lo = *src.get(ip).ok_or((ip, "truncated back-reference offset".to_string()))? as usize;
            ip += 1;
            let off = ((ctrl & 0x1f) << 8) + lo + 1;
            if off > out.len() {
                return Err((ip, format!("back-reference {off} bytes before the start of the output")));
            }
            let n = len + 2;
            if out.len() + n > expected {
                return Err((ip, "decompressed data longer than declared".into()));
            }
            let start = out.len() - off;
            for k in 0..n {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected {
        return Err((
            src.len(),
            format!("decompressed {} bytes, header declares {expected}", out.len()),
        ));
    }
    Ok(out)
}

/// Compresses `src` with a 3-byte hash of previous positions (greedy matching).
pub fn lzf_compress(src: &[u8]) -> Vec<u8> {
    const HLOG: usize = 16;
    const MAX_OFF: usize = 1 << 13;
    const MAX_REF: usize = (1 << 8) + (1 << 3);
    let mut table = vec![usize::MAX; 1 << HLOG];
    let mut out = Vec::with_capacity(src.len() + src.len() / 16 + 8);
    let mut lit: Vec<u8> = Vec::with_capacity(32);
    let flush = |out: &mut Vec<u8>, lit: &mut Vec<u8>| {
        if !lit.is_empty() {
            out.push((lit.len() - 1) as u8);
            out.extend_from_slice(lit);
            lit.clear();
        }
    };
    let n = src.len();
    let mut ip = 0;
    while ip < n {
        if ip + 2 < n {
            let v = (src[ip] as u32) << 16 | (src[ip + 1] as u32) << 8 | src[ip + 2] as u32;
            let h = ((v.wrapping_mul(2654435761)) >> (32 - HLOG)) as usize;
            let r = table[h];
            table[h] = ip;
            if r != usize::MAX && ip - r - 1 < MAX_OFF && src[r..r + 3] == src[ip..ip + 3] {
                let maxlen = (n - ip).min(MAX_REF);
                let mut len = 3;
                while len < maxlen && src[r + len] == src[ip + len] {
                    len += 1;
                }
                flush(&mut out, &mut lit);
                let off = ip - r - 1;
                let l = len - 2;
                if l < 7 {
                    out.push(((l << 5) | (off >> 8)) as u8);
                } else {
                    out.push(((7 << 5) | (off >> 8)) as u8);
                    out.push((l - 7) as u8);
                }
                out.push((off & 0xff) as u8);
                ip += len;
                continue;
            }
        }
        lit.push(src[ip]);
        ip += 1;
        if lit.len() == 32 {
            flush(&mut out, &mut lit);
        }
    }
    flush(&mut out, &mut lit);
    out
}
