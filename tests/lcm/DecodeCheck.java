// Decodes messages that C++ (lqdg::host::LcmTelemetry, via lqdg-lcm-peer sample) encoded, the way
// lcm-spy does: the 8-byte fingerprint at the front of the bytes is looked up in lcm-spy's own
// type database (lcm.spy.LCMTypeDatabase, which scans the classpath: lcm.jar + the project's
// types jar), and the class found decodes the bytes. Every public field of the class is then
// compared with DIR/<type>.expected ("fingerprint <hex>", then "<field> <values...>", written
// from the source record), exactly for doubles and integers; a field missing from either side
// is a failure too.
//
//   java -cp lcm.jar:lqdg_lcm_types.jar:<dir of DecodeCheck.class> DecodeCheck DIR TYPE...
// Exit 0 if every TYPE decoded to its expected values, 1 if not, 2 on bad usage.
import java.lang.reflect.Array;
import java.lang.reflect.Field;
import java.lang.reflect.InvocationTargetException;
import java.lang.reflect.Modifier;
import java.nio.ByteBuffer;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.ArrayList;
import java.util.Arrays;
import java.util.HashSet;
import java.util.List;
import java.util.Set;

public final class DecodeCheck {
  private static final List<String> problems = new ArrayList<>();

  public static void main(String[] args) throws Exception {
    if (args.length < 2) {
      System.err.println("usage: DecodeCheck DIR TYPE... (e.g. DecodeCheck out telemetry_t)");
      System.exit(2);
    }
    lcm.spy.LCMTypeDatabase spyTypes = new lcm.spy.LCMTypeDatabase();
    for (int a = 1; a < args.length; ++a) {
      check(spyTypes, args[0], args[a]);
    }
    for (String p : problems) System.out.println("FAIL " + p);
    System.out.println(problems.isEmpty() ? "DecodeCheck: all " + (args.length - 1)
        + " types decoded to the expected values" : "DecodeCheck: " + problems.size()
        + " problem(s)");
    System.exit(problems.isEmpty() ? 0 : 1);
  }

  private static void fail(String type, String what) {
    problems.add(type + ": " + what);
  }

  private static void check(lcm.spy.LCMTypeDatabase spyTypes, String dir, String type)
      throws Exception {
    byte[] bytes = Files.readAllBytes(Paths.get(dir, type + ".bin"));
    List<String> lines =
        Files.readAllLines(Paths.get(dir, type + ".expected"), StandardCharsets.UTF_8);
    if (bytes.length < 8) {
      fail(type, "only " + bytes.length + " bytes");
      return;
    }
    long fingerprint = ByteBuffer.wrap(bytes, 0, 8).getLong();
    Class<?> cls = spyTypes.getClassByFingerprint(fingerprint);
    if (cls == null) {
      fail(type, String.format("lcm-spy's type database has no class for fingerprint %016x "
          + "(C++ and Java types made from different .lcm files?)", fingerprint));
      return;
    }
    if (!cls.getName().equals("lqdg_lcm." + type)) {
      fail(type, "fingerprint maps to " + cls.getName());
      return;
    }
    Object msg;
    try {
      msg = cls.getConstructor(byte[].class).newInstance((Object) bytes);
    } catch (InvocationTargetException e) {
      fail(type, "decode failed: " + e.getCause());
      return;
    }

    Set<String> seen = new HashSet<>();
    int compared = 0;
    for (String line : lines) {
      if (line.isEmpty()) continue;
      String[] tok = line.split(" ");
      String name = tok[0];
      if (name.equals("fingerprint")) {
        long want = Long.parseUnsignedLong(tok[1], 16);
        long have = cls.getField("LCM_FINGERPRINT").getLong(null);
        if (want != have || want != fingerprint) {
          fail(type, String.format("fingerprint: C++ %016x, bytes %016x, Java %016x", want,
              fingerprint, have));
        }
        continue;
      }
      Field f;
      try {
        f = cls.getField(name);
      } catch (NoSuchFieldException e) {
        fail(type, "the Java class has no field " + name);
        continue;
      }
      seen.add(name);
      Object v = f.get(msg);
      String[] want = Arrays.copyOfRange(tok, 1, tok.length);
      if (f.getType().isArray()) {
        int n = Array.getLength(v);
        if (n != want.length) {
          fail(type, name + ": " + n + " elements, expected " + want.length);
          continue;
        }
        for (int i = 0; i < n; ++i) {
          compare(type, name + "[" + i + "]", Array.get(v, i), want[i]);
        }
      } else if (v instanceof String) {
        compare(type, name, v, String.join(" ", want));
      } else if (want.length != 1) {
        fail(type, name + ": " + want.length + " expected values for a scalar");
      } else {
        compare(type, name, v, want[0]);
      }
      ++compared;
    }
    for (Field f : cls.getFields()) {
      int m = f.getModifiers();
      if (!Modifier.isStatic(m) && !seen.contains(f.getName())) {
        fail(type, "field " + f.getName() + " was not checked (missing from the expected file)");
      }
    }
    System.out.println(String.format("ok   %s: fingerprint %016x found by lcm-spy's type database,"
        + " %d fields equal", type, fingerprint, compared));
  }

  private static void compare(String type, String name, Object have, String want) {
    boolean ok;
    if (have instanceof Double) {
      double w = Double.parseDouble(want);
      ok = Double.doubleToLongBits(w) == Double.doubleToLongBits((Double) have);
    } else if (have instanceof Float) {
      ok = Float.floatToIntBits(Float.parseFloat(want)) == Float.floatToIntBits((Float) have);
    } else if (have instanceof Long || have instanceof Integer || have instanceof Short
        || have instanceof Byte) {
      ok = Long.parseLong(want) == ((Number) have).longValue();
    } else if (have instanceof Boolean) {
      ok = Boolean.parseBoolean(want) == (Boolean) have;
    } else {
      ok = want.equals(String.valueOf(have));
    }
    if (!ok) fail(type, name + ": decoded " + have + ", expected " + want);
  }
}
