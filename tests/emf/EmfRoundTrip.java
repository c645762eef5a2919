import java.io.File;
import java.io.IOException;
import java.nio.file.Files;
import java.nio.file.Path;
import java.nio.file.Paths;
import java.util.ArrayList;
import java.util.Collections;
import java.util.List;
import java.util.Map;

import org.eclipse.emf.common.util.Diagnostic;
import org.eclipse.emf.common.util.TreeIterator;
import org.eclipse.emf.common.util.URI;
import org.eclipse.emf.ecore.EObject;
import org.eclipse.emf.ecore.EPackage;
import org.eclipse.emf.ecore.EReference;
import org.eclipse.emf.ecore.EStructuralFeature;
import org.eclipse.emf.ecore.EcorePackage;
import org.eclipse.emf.ecore.resource.Resource;
import org.eclipse.emf.ecore.resource.ResourceSet;
import org.eclipse.emf.ecore.resource.impl.ResourceSetImpl;
import org.eclipse.emf.ecore.util.Diagnostician;
import org.eclipse.emf.ecore.util.EcoreUtil;
import org.eclipse.emf.ecore.xmi.impl.EcoreResourceFactoryImpl;
import org.eclipse.emf.ecore.xmi.impl.XMIResourceFactoryImpl;

/**
 * Loads models with the real Eclipse EMF runtime, validates them and saves them back.
 *
 * <pre>
 * java EmfRoundTrip --metamodel DIR --base DIR --out DIR [--schema-location] MODEL...
 * </pre>
 *
 * Every {@code .ecore} in the metamodel folder is loaded at its file URI (so that the
 * cross-package types {@code assembly.ecore#//Component} resolve to the same objects) and
 * registered by its nsURI; the packages are validated with the Diagnostician. Then every
 * MODEL (a path under the base folder) is loaded, all references are resolved, every
 * unresolved proxy is reported, each root is validated with the Diagnostician, and each
 * model resource (including those loaded on demand through an href) is saved with EMF's
 * default options under the output folder at the same path relative to the base folder,
 * so that relative hrefs stay valid. With {@code --schema-location} the metamodel is
 * neither loaded nor registered beforehand: EMF must find each package through the
 * model's {@code xsi:schemaLocation}, as Eclipse's reflective editor does. The metamodel folder is copied to the output folder
 * at its relative place too, so that relative xsi:schemaLocation paths stay valid.
 *
 * Output lines: {@code PACKAGE nsURI file}, {@code LOADED file}, {@code DIAGNOSTIC
 * severity file: message}, {@code UNRESOLVED file: feature -> uri}, {@code SAVED file}.
 * Exit status 0 when there is no Diagnostician error and no unresolved proxy, 1 when
 * there is one, 2 on bad usage or an exception.
 */
public final class EmfRoundTrip {

    private EmfRoundTrip() {
    }

    public static void main(String[] args) {
        try {
            System.exit(run(args));
        } catch (Exception e) {
            System.out.println("EXCEPTION " + e);
            e.printStackTrace(System.out);
            System.exit(2);
        }
    }

    private static int usage(String message) {
        System.err.println("error: " + message);
        System.err.println("usage: java EmfRoundTrip --metamodel DIR --base DIR --out DIR [--schema-location] MODEL...");
        return 2;
    }

    static int run(String[] args) throws IOException {
        Path metamodel = null;
        Path base = null;
        Path out = null;
        List<Path> models = new ArrayList<>();
        boolean bySchemaLocation = false;
        for (int i = 0; i < args.length; i++) {
            String a = args[i];
            if (a.equals("--metamodel") || a.equals("--base") || a.equals("--out")) {
                if (i + 1 >= args.length) {
                    return usage(a + " needs a value");
                }
                Path value = Paths.get(args[++i]).toAbsolutePath().normalize();
                if (a.equals("--metamodel")) {
                    metamodel = value;
                } else if (a.equals("--base")) {
                    base = value;
                } else {
                    out = value;
                }
            } else if (a.equals("--schema-location")) {
                bySchemaLocation = true;
            } else if (a.startsWith("--")) {
                return usage("unknown option " + a);
            } else {
                models.add(Paths.get(a).toAbsolutePath().normalize());
            }
        }
        if (metamodel == null || base == null || out == null) {
            return usage("--metamodel, --base and --out are required");
        }
        int errors = 0;

        ResourceSet rs = new ResourceSetImpl();
        Map<String, Object> factories = rs.getResourceFactoryRegistry().getExtensionToFactoryMap();
        factories.put("ecore", new EcoreResourceFactoryImpl());
        factories.put("xmi", new XMIResourceFactoryImpl());
        factories.put(Resource.Factory.Registry.DEFAULT_EXTENSION, new XMIResourceFactoryImpl());
        rs.getPackageRegistry().put(EcorePackage.eNS_URI, EcorePackage.eINSTANCE);

        // 1. The metamodel: load every .ecore at its file URI, register it by nsURI.
        List<Path> ecores = new ArrayList<>();
        try (var stream = Files.list(metamodel)) {
            stream.filter(p -> p.toString().endsWith(".ecore")).sorted().forEach(ecores::add);
        }
        if (ecores.isEmpty()) {
            return usage("no .ecore file in " + metamodel);
        }
        List<EPackage> packages = new ArrayList<>();
        for (Path ecore : bySchemaLocation ? new ArrayList<Path>() : ecores) {
            Resource r = rs.getResource(fileUri(ecore), true);
            for (EObject root : r.getContents()) {
                if (root instanceof EPackage) {
                    EPackage p = (EPackage) root;
                    rs.getPackageRegistry().put(p.getNsURI(), p);
                    packages.add(p);
                    System.out.println("PACKAGE " + p.getNsURI() + " " + ecore);
                }
            }
        }
        for (Path ecore : bySchemaLocation ? new ArrayList<Path>() : ecores) {
            Resource r = rs.getResource(fileUri(ecore), false);
            EcoreUtil.resolveAll(r);
            errors += reportUnresolved(r, ecore.toString());
            errors += reportErrors(r);
        }
        for (EPackage p : packages) {
            errors += validate(p, p.eResource().getURI().toFileString());
        }

        // 2. The models: load, resolve every reference, validate.
        List<Resource> loaded = new ArrayList<>();
        for (Path model : models) {
            if (!model.startsWith(base)) {
                return usage(model + " is not under the base folder " + base);
            }
            try {
                loaded.add(rs.getResource(fileUri(model), true));
                System.out.println("LOADED " + model);
            } catch (RuntimeException e) {
                Throwable cause = e.getCause() != null ? e.getCause() : e;
                System.out.println("DIAGNOSTIC ERROR " + model + ": cannot load: " + cause);
                errors++;
            }
        }
        if (errors > 0) {
            System.out.println("FAILED " + errors + " error(s)");
            return 1;
        }
        EcoreUtil.resolveAll(rs);
        List<Resource> instances = new ArrayList<>();
        for (Resource r : new ArrayList<>(rs.getResources())) {
            String file = r.getURI().isFile() ? r.getURI().toFileString() : r.getURI().toString();
            if (file.endsWith(".ecore") || r.getURI().toString().equals(EcorePackage.eNS_URI)) {
                if (bySchemaLocation) {
                    for (EObject root : r.getContents()) {
                        if (root instanceof EPackage) {
                            System.out.println("PACKAGE " + ((EPackage) root).getNsURI() + " " + file
                                    + " (from xsi:schemaLocation)");
                        }
                    }
                }
                continue;
            }
            errors += reportErrors(r);
            if (r.getContents().isEmpty()) {
                continue;  // a document referred to that could not be loaded
            }
            if (!loaded.contains(r)) {
                System.out.println("LOADED " + file + " (on demand)");
            }
            instances.add(r);
            errors += reportUnresolved(r, file);
            for (EObject root : r.getContents()) {
                errors += validate(root, file);
            }
        }

        // 3. Save every model resource under the output folder, same relative layout.
        //    Every URI is changed before the first save so that hrefs are relative to
        //    the new places.
        List<Path> targets = new ArrayList<>();
        for (Resource r : instances) {
            Path source = Paths.get(r.getURI().toFileString()).toAbsolutePath().normalize();
            if (!source.startsWith(base)) {
                System.out.println("DIAGNOSTIC ERROR " + source + ": outside the base folder " + base);
                errors++;
                targets.add(null);
                continue;
            }
            Path target = out.resolve(base.relativize(source));
            targets.add(target);
            r.setURI(fileUri(target));
        }
        if (metamodel.startsWith(base)) {
            Path copy = out.resolve(base.relativize(metamodel));
            Files.createDirectories(copy);
            for (Path ecore : ecores) {
                Files.copy(ecore, copy.resolve(ecore.getFileName()),
                        java.nio.file.StandardCopyOption.REPLACE_EXISTING);
            }
        }
        for (int i = 0; i < instances.size(); i++) {
            Path target = targets.get(i);
            if (target == null) {
                continue;
            }
            Files.createDirectories(target.getParent());
            instances.get(i).save(Collections.emptyMap());
            System.out.println("SAVED " + target);
        }
        System.out.println(errors == 0 ? "OK" : "FAILED " + errors + " error(s)");
        return errors == 0 ? 0 : 1;
    }

    private static URI fileUri(Path p) {
        return URI.createFileURI(p.toAbsolutePath().normalize().toString());
    }

    /** Load-time errors and warnings that EMF records on a resource (unknown features...). */
    private static int reportErrors(Resource r) {
        for (Resource.Diagnostic d : r.getWarnings()) {
            System.out.println("DIAGNOSTIC WARNING " + d.getLocation() + ":" + d.getLine() + ": " + d.getMessage());
        }
        for (Resource.Diagnostic d : r.getErrors()) {
            System.out.println("DIAGNOSTIC ERROR " + d.getLocation() + ":" + d.getLine() + ": " + d.getMessage());
        }
        return r.getErrors().size();
    }

    private static int reportUnresolved(Resource r, String file) {
        int count = 0;
        for (TreeIterator<EObject> it = r.getAllContents(); it.hasNext();) {
            EObject o = it.next();
            for (EReference ref : o.eClass().getEAllReferences()) {
                if (ref.isContainment() || ref.isDerived() || ref.isTransient()) {
                    continue;
                }
                count += reportProxies(o, ref, file);
            }
            // The types of typed elements in the metamodel are references too.
            if (o.eIsProxy()) {
                System.out.println("UNRESOLVED " + file + ": " + EcoreUtil.getURI(o));
                count++;
            }
        }
        return count;
    }

    private static int reportProxies(EObject o, EStructuralFeature ref, String file) {
        int count = 0;
        Object value = o.eGet(ref, false);
        List<?> values = ref.isMany()
                ? ((org.eclipse.emf.ecore.util.InternalEList<?>) value).basicList()
                : Collections.singletonList(value);
        for (Object v : values) {
            if (v instanceof EObject && ((EObject) v).eIsProxy()) {
                EObject proxy = (EObject) v;
                System.out.println("UNRESOLVED " + file + ": " + EcoreUtil.getURI(o).fragment() + "."
                        + ref.getName() + " -> " + ((org.eclipse.emf.ecore.InternalEObject) proxy).eProxyURI());
                count++;
            }
        }
        return count;
    }

    private static int validate(EObject root, String file) {
        Diagnostic d = Diagnostician.INSTANCE.validate(root);
        return print(d, file);
    }

    private static int print(Diagnostic d, String file) {
        int errors = 0;
        List<Diagnostic> leaves = d.getChildren().isEmpty() && d.getSeverity() != Diagnostic.OK
                ? Collections.singletonList(d) : d.getChildren();
        for (Diagnostic c : leaves) {
            if (!c.getChildren().isEmpty()) {
                errors += print(c, file);
                continue;
            }
            String severity = c.getSeverity() == Diagnostic.ERROR ? "ERROR"
                    : c.getSeverity() == Diagnostic.WARNING ? "WARNING"
                    : c.getSeverity() == Diagnostic.INFO ? "INFO" : "OK";
            System.out.println("DIAGNOSTIC " + severity + " " + file + ": " + c.getMessage());
            if (c.getSeverity() >= Diagnostic.ERROR) {
                errors++;
            }
        }
        return errors;
    }
}
