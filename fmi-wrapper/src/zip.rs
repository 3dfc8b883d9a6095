//! Minimal store-only (no compression) ZIP writer, enough for FMUs.
//! Files are written with method 0, CRC-32, DOS timestamp 1980-01-01,
//! forward-slash paths, no ZIP64 (each file and the archive must stay < 4 GiB).

use crate::crc32::crc32;

pub struct ZipWriter {
    buf: Vec<u8>,
    central: Vec<u8>,
    count: u16,
    names: Vec<String>,
}

impl Default for ZipWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl ZipWriter {
    pub fn new() -> ZipWriter {
        ZipWriter {
            buf: Vec::new(),
            central: Vec::new(),
            count: 0,
            names: Vec::new(),
        }
    }

    pub fn add(&mut self, name: &str, data: &[u8]) -> Result<(), String> {
        if name.is_empty()
            || name.starts_with('/')
            || name.contains('\\')
            || name.split('/').any(|c| c == "..")
        {
            return Err(format!("invalid path in archive: {name:?}"));
        }
        if self.names.iter().any(|n| n == name) {
            return Err(format!("duplicate path in archive: {name:?}"));
        }
        if data.len() >= u32::MAX as usize
            || self.buf.len() + data.len() >= u32::MAX as usize
            || self.count == u16::MAX
        {
            return Err("archive too large for a non-ZIP64 writer".into());
        }
        let crc = crc32(data);
        let offset = self.buf.len() as u32;
        let n = name.as_bytes();
        let (time, date) = (0u16, (1u16 << 5) | 1); // 1980-01-01 00:00 (DOS date: years since 1980 = 0, month 1, day 1)
                                                    // local file header
        let b = &mut self.buf;
        b.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        b.extend_from_slice(&20u16.to_le_bytes()); // version needed
        b.extend_from_slice(&0x0800u16.to_le_bytes()); // flags: UTF-8 names
        b.extend_from_slice(&0u16.to_le_bytes()); // method: store
        b.extend_from_slice(&time.to_le_bytes());
        b.extend_from_slice(&date.to_le_bytes());
        b.extend_from_slice(&crc.to_le_bytes());
        b.extend_from_slice(&(data.len() as u32).to_le_bytes());
        b.extend_from_slice(&(data.len() as u32).to_le_bytes());
        b.extend_from_slice(&(n.len() as u16).to_le_bytes());
        b.extend_from_slice(&0u16.to_le_bytes()); // extra length
        b.extend_from_slice(n);
        b.extend_from_slice(data);
        // central directory entry
        let c = &mut self.central;
        c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        c.extend_from_slice(&((3u16 << 8) | 20).to_le_bytes()); // made by: unix, 2.0
        c.extend_from_slice(&20u16.to_le_bytes());
        c.extend_from_slice(&0x0800u16.to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&time.to_le_bytes());
        c.extend_from_slice(&date.to_le_bytes());
        c.extend_from_slice(&crc.to_le_bytes());
        c.extend_from_slice(&(data.len() as u32).to_le_bytes());
        c.extend_from_slice(&(data.len() as u32).to_le_bytes());
        c.extend_from_slice(&(n.len() as u16).to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes()); // extra
        c.extend_from_slice(&0u16.to_le_bytes()); // comment
        c.extend_from_slice(&0u16.to_le_bytes()); // disk
        c.extend_from_slice(&0u16.to_le_bytes()); // internal attrs
        c.extend_from_slice(&((0o100644u32) << 16).to_le_bytes()); // external attrs: -rw-r--r--
        c.extend_from_slice(&offset.to_le_bytes());
        c.extend_from_slice(n);
        self.count += 1;
        self.names.push(name.to_string());
        Ok(())
    }

    pub fn finish(mut self) -> Vec<u8> {
        let cd_offset = self.buf.len() as u32;
        let cd_size = self.central.len() as u32;
        self.buf.extend_from_slice(&self.central);
        let b = &mut self.buf;
        b.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        b.extend_from_slice(&0u16.to_le_bytes());
        b.extend_from_slice(&0u16.to_le_bytes());
        b.extend_from_slice(&self.count.to_le_bytes());
        b.extend_from_slice(&self.count.to_le_bytes());
        b.extend_from_slice(&cd_size.to_le_bytes());
        b.extend_from_slice(&cd_offset.to_le_bytes());
        b.extend_from_slice(&0u16.to_le_bytes());
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rejects_bad_names() {
        let mut z = ZipWriter::new();
        assert!(z.add("../x", b"").is_err());
        assert!(z.add("a\\b", b"").is_err());
        assert!(z.add("/abs", b"").is_err());
        z.add("a/b.txt", b"hi").unwrap();
        assert!(z.add("a/b.txt", b"hi").is_err());
        let bytes = z.finish();
        assert_eq!(&bytes[..4], b"PK\x03\x04");
    }
}
