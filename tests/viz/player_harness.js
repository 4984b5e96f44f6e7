// Runs the HTML player's script under node with a stub DOM (canvas calls do nothing) and a
// hand-driven requestAnimationFrame, then prints what the controls show after each step.
// Usage: node player_harness.js PAGE.html STEPS_JSON   (steps: [["click", id] | ["frame", ms] |
// ["set", id, value] | ["input", id]])
"use strict";
const fs = require("fs");
const vm = require("vm");
const page = fs.readFileSync(process.argv[2], "utf8");
const steps = JSON.parse(process.argv[3]);
const data = /<script type="application\/json" id="fleet-data">([\s\S]*?)<\/script>/.exec(page)[1];
const code = /<script>([\s\S]*?)<\/script>/.exec(page)[1];

function context() {
  return new Proxy({}, {
    get: (target, key) => (key in target ? target[key] : () => ({width: 0})),
    set: (target, key, value) => { target[key] = value; return true; },
  });
}
function element(id) {
  return {
    id: id, tagName: "DIV", style: {}, textContent: "", innerHTML: "", value: "", checked: false,
    width: 0, height: 0, handlers: {},
    addEventListener(type, fn) { this.handlers[type] = fn; },
    getContext() { return context(); },
    appendChild() {},
  };
}
const elements = {};
["scene", "play", "time", "clock", "speed", "loop", "legend", "player"].forEach((id) => {
  elements[id] = element(id);
});
elements["fleet-data"] = Object.assign(element("fleet-data"), {textContent: data});
elements.speed.value = String(JSON.parse(data).speed);
const frames = [];
const sandbox = {
  document: {
    getElementById: (id) => elements[id],
    createElement: () => element(""),
    addEventListener() {},
  },
  window: {innerWidth: 1000, innerHeight: 800, devicePixelRatio: 1, location: {hash: ""}},
  requestAnimationFrame: (fn) => { frames.push(fn); },
  Image: function () {},
  Map: Map, Set: Set, Math: Math, JSON: JSON, Float64Array: Float64Array,
  parseFloat: parseFloat, parseInt: parseInt,
};
vm.runInNewContext(code, sandbox);
const out = [];
let now = 0;
for (const step of steps) {
  if (step[0] === "click") { elements[step[1]].handlers.click(); }
  if (step[0] === "set") { elements[step[1]].value = step[2]; }
  if (step[0] === "input") { elements[step[1]].handlers.input(); }
  if (step[0] === "frame") {
    now += step[1];
    const due = frames.splice(0, frames.length);
    due.forEach((fn) => fn(now));
  }
  out.push({clock: elements.clock.textContent, slider: Number(elements.time.value),
    button: elements.play.innerHTML});
}
process.stdout.write(JSON.stringify(out));
