// A display wall's tile (docs/streaming.md): receives only its tile's pieces of each frame, draws
// them off screen, acknowledges the frame and shows it when the server says every tile has it
// ({"type": "swap", "seq": k}), so the tiles change together.
const params = new URLSearchParams(location.search);
const token = params.get('token') || '';
const address = params.get('tile') || '';
const {FrameAssembler, drawPieces} = await import('./frames.js?token=' + encodeURIComponent(token));

const canvas = document.getElementById('tile');
const state = {tile: null, received: -1, shown: -1, swaps: 0, frames: 0, swapWanted: -1, lastHeader: null};
window.vl3wall = state;  // for the browser tests

let ready = null;  // the newest frame drawn off screen, waiting for its swap: {seq, canvas}
const assembler = new FrameAssembler();
const ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}&tile=${encodeURIComponent(address)}`);
ws.binaryType = 'arraybuffer';
ws.onmessage = (event) => (typeof event.data === 'string' ? onText(JSON.parse(event.data)) : onFrame(event.data));

function onText(message) {
  if (message.type === 'scene' && message.wall) {
    const [column, row] = address.split(',').map(Number);
    state.tile = message.wall.tiles.find((t) => t.tile[0] === column && t.tile[1] === row) || null;
    if (state.tile) {
      canvas.width = state.tile.width;
      canvas.height = state.tile.height;
    }
  } else if (message.type === 'swap') {
    state.swapWanted = Math.max(state.swapWanted, message.seq);
    showIfSwapped();
  }
}

async function onFrame(buffer) {
  const frame = await assembler.add(buffer);
  if (!frame || !state.tile) return;
  const offscreen = new OffscreenCanvas(state.tile.width, state.tile.height);
  // The tile's corner in the full-size frame; pieces are scaled up to it while the view moves.
  drawPieces(offscreen.getContext('2d'), frame, state.tile.x, state.tile.y);
  ready = {seq: frame.header.seq, canvas: offscreen};
  state.received = frame.header.seq;
  state.frames += 1;
  state.lastHeader = frame.header;
  ws.send(JSON.stringify({type: 'ack', seq: frame.header.seq}));
  showIfSwapped();
}

// The swap may come before the last piece when this tile was not waited for.
function showIfSwapped() {
  if (!ready || ready.seq > state.swapWanted) return;
  const g = canvas.getContext('2d');
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.drawImage(ready.canvas, 0, 0);
  state.shown = ready.seq;
  state.swaps += 1;
  ready = null;
}
