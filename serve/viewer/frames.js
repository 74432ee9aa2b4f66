// Frames as `vl3 serve` sends them (docs/streaming.md): each piece one binary message, a 4-byte
// little-endian length, a JSON header, then a PNG or JPEG of the piece at x, y of the frame;
// `pieces` of them (this page's) make frame `seq`. Shared by the viewer and the wall page.
export function parsePiece(buffer) {
  const bytes = new Uint8Array(buffer);
  const length = bytes[0] | (bytes[1] << 8) | (bytes[2] << 16) | (bytes[3] << 24);
  const header = JSON.parse(new TextDecoder().decode(bytes.subarray(4, 4 + length)));
  return {header, image: bytes.subarray(4 + length)};
}

// Collects a frame's pieces; add() resolves with the whole frame once its last piece is in
// ({header, pieces: [{header, blob, bitmap}]}, decoded), else with null.
export class FrameAssembler {
  constructor() {
    this.seq = null;
    this.parts = [];
  }

  async add(buffer) {
    const {header, image} = parsePiece(buffer);
    if (header.seq !== this.seq) {
      this.seq = header.seq;
      this.parts = [];
    }
    if (header.pieces > 0) {
      const blob = new Blob([image], {type: header.codec === 'png' ? 'image/png' : 'image/jpeg'});
      this.parts.push({header, blob, bitmap: createImageBitmap(blob)});
    }
    if (this.parts.length < header.pieces) return null;
    const parts = this.parts;
    this.seq = null;
    this.parts = [];
    for (const part of parts) part.bitmap = await part.bitmap;
    return {header, pieces: parts};
  }
}

// Draws a frame's pieces on `g`, the frame's pixel (0, 0) at (-originX, -originY) of the canvas
// and every piece scaled from the frame's size (smaller while the view moves) to the full one.
export function drawPieces(g, frame, originX = 0, originY = 0) {
  const h = frame.header;
  const sx = h.full_width / h.frame_width, sy = h.full_height / h.frame_height;
  g.imageSmoothingEnabled = true;
  for (const {header: p, bitmap} of frame.pieces)
    g.drawImage(bitmap, p.x * sx - originX, p.y * sy - originY, p.width * sx, p.height * sy);
}
